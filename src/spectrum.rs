//! Harmonic analysis of steady-state records with rustfft.
//!
//! A record of R whole revolutions at N samples per revolution (R·N a power of two) has the k-th
//! harmonic of the running speed exactly at FFT bin k·R, so there is no leakage and no window.
//! Convention: x(t) = Σ_k A_k cos(k Ω t + φ_k), t = 0 at the first sample (shaft angle 0);
//! A_0 is the mean, A_k = 2|X_{kR}|/(RN), φ_k = arg X_{kR}.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};

/// Amplitude and phase of one harmonic.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Harmonic {
    /// Order k (kX).
    pub order: usize,
    /// Amplitude A_k (units of the signal; for k = 0 the mean).
    pub amplitude: f64,
    /// Phase φ_k [rad] of A_k cos(kΩt + φ_k).
    pub phase: f64,
}

/// Harmonics 0X…`max_order`X of a signal of `revs` whole revolutions.
pub fn harmonics(signal: &[f64], revs: usize, max_order: usize) -> Vec<Harmonic> {
    let n = signal.len();
    let mut buf: Vec<Complex<f64>> = signal.iter().map(|&v| Complex::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    (0..=max_order)
        .map(|k| {
            let bin = k * revs;
            let x = if bin < n { buf[bin] } else { Complex::new(0.0, 0.0) };
            let amp = if k == 0 { x.re / n as f64 } else { 2.0 * x.norm() / n as f64 };
            Harmonic { order: k, amplitude: amp, phase: if k == 0 { 0.0 } else { x.arg() } }
        })
        .collect()
}

/// One-sided amplitude spectrum (frequency [Hz], amplitude) of a record sampled at `dt` [s].
pub fn amplitude_spectrum(signal: &[f64], dt: f64) -> Vec<(f64, f64)> {
    let n = signal.len();
    let mut buf: Vec<Complex<f64>> = signal.iter().map(|&v| Complex::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    (0..=n / 2)
        .map(|k| (k as f64 / (n as f64 * dt), if k == 0 { buf[0].norm() / n as f64 } else { 2.0 * buf[k].norm() / n as f64 }))
        .collect()
}
