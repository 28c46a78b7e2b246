//! ψ, the angle of the second crack (CR2) from the first (CR1): its one rule and its one check.
//!
//! ψ is CR2's rotor-fixed angle measured from CR1's, in the direction of rotation (about +x, from
//! +y toward +z; `docs/MODEL.md`). Whatever sets ψ — a sweep grid's `grid.psi_deg`, a sampled
//! design's `sample.params.psi_deg`, `simulate --psi` — checks it against [`PSI_DEG`] and places
//! CR2 with [`cr2_angle`], so that the same ψ gives the same CR2 angle, bit for bit, on every path.
//! [`psi_deg_between`] is the way back: the ψ in [0°, 360°) that records and summaries report.

use super::limits::Range;
use crate::error::Result;

/// The allowed ψ [deg]: finite and within ±3600° (ten turns either way).
///
/// ψ matters only modulo 360°. Ten turns let an axis or a distribution be written across
/// several turns (−720…720, say) and refuse a value like 1e300 at once, naming the field or flag
/// the user wrote (exit code 2), instead of letting CR1 + ψ fail later under a name the user
/// never wrote (`cracks[1].angle`, whose range [`super::limits::ANGLE`] is ±6283 rad, 1000 turns)
/// or turn to rounding noise (1e20° is 1.7e18 rad, where f64 values are 256 rad apart). At the
/// bound CR2's angle is about 62.8 rad from CR1's, still exact to 1e-14 rad in f64.
pub const PSI_DEG: Range = Range { lo: -3600.0, lo_open: false, hi: 3600.0, unit: "deg" };

/// Refuse a ψ [deg] outside [`PSI_DEG`] (or not finite), naming `field` (`--psi`,
/// `grid.psi_deg[3]`) and the allowed range: "must be finite and in [-3600, 3600] deg".
pub fn check(field: impl Into<String>, psi_deg: f64) -> Result<()> {
    PSI_DEG.check(field, psi_deg)
}

/// CR2's rotor-fixed angle [rad] for CR1's rotor-fixed angle `cr1_rad` [rad] and ψ `psi_deg`
/// [deg]: CR1's angle + ψ (the rule of every caller; not reduced modulo 2π, so a model's own
/// angles pass through unchanged).
pub fn cr2_angle(cr1_rad: f64, psi_deg: f64) -> f64 {
    cr1_rad + psi_deg.to_radians()
}

/// ψ [deg] in [0, 360) of CR2 at `cr2_rad` [rad] from CR1 at `cr1_rad` [rad]: the inverse of
/// [`cr2_angle`] up to whole turns, with −0 and values within 1e-9° below 360° reported as 0.
pub fn psi_deg_between(cr1_rad: f64, cr2_rad: f64) -> f64 {
    let p = (cr2_rad - cr1_rad).to_degrees().rem_euclid(360.0);
    // −1e-15° wraps to 360 − 1e-15 (= 360.0 in f64): that is 0.
    if 360.0 - p < 1e-9 {
        0.0
    } else {
        p + 0.0
    }
}
