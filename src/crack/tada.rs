//! Tada's geometry functions of an edge-cracked strip of height h with crack depth α, s = α/h
//! (Tada, Paris & Irwin, "The Stress Analysis of Cracks Handbook", 3rd ed., ASME 2000; F_II and
//! F_III constants as in the P&D literature). λ = π s / 2.

use std::f64::consts::PI;

/// sqrt(tan λ / λ), with its s → 0 limit 1 (series 1 + λ²/6 below λ = 1e-4).
fn tan_ratio_sqrt(s: f64) -> f64 {
    let l = 0.5 * PI * s;
    if l < 1e-4 {
        (1.0 + l * l / 3.0).sqrt()
    } else {
        (l.tan() / l).sqrt()
    }
}

/// Tension: F1(s) = sqrt(tan λ/λ) [0.752 + 2.02 s + 0.37 (1 − sin λ)³] / cos λ.
pub fn f1(s: f64) -> f64 {
    let l = 0.5 * PI * s;
    tan_ratio_sqrt(s) * (0.752 + 2.02 * s + 0.37 * (1.0 - l.sin()).powi(3)) / l.cos()
}

/// Pure bending: F2(s) = sqrt(tan λ/λ) [0.923 + 0.199 (1 − sin λ)⁴] / cos λ.
pub fn f2(s: f64) -> f64 {
    let l = 0.5 * PI * s;
    tan_ratio_sqrt(s) * (0.923 + 0.199 * (1.0 - l.sin()).powi(4)) / l.cos()
}

/// In-plane shear: F_II(s) = (1.122 − 0.561 s + 0.085 s² + 0.180 s³) / sqrt(1 − s).
pub fn f_ii(s: f64) -> f64 {
    (1.122 - 0.561 * s + 0.085 * s * s + 0.180 * s.powi(3)) / (1.0 - s).sqrt()
}

/// Anti-plane shear: F_III(s) = sqrt(tan λ/λ).
pub fn f_iii(s: f64) -> f64 {
    tan_ratio_sqrt(s)
}
