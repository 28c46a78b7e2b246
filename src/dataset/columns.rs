//! The column schema of a flat record, as the manifest lists it: every column's name, type, SI
//! unit and description (where each channel is measured and by which sensor), in line order.

use crate::channels::{channel_columns, channel_location, channel_unit, has_orbit, ChannelKind};
use crate::model::RotorSpec;
use crate::reduced::Precision;
use crate::sensor::{Sensors, CLEAN};
use crate::sweep::record::ORDERS;
use crate::sweep::{Sweep, SweepSpec};
use serde::Serialize;

/// One column of a flat record, for the manifest.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct Column {
    /// Name.
    pub name: String,
    /// `int`, `float` (f64), `float32`, `bool`, `string`, `list<float>[n]`, `list<float32>[n]`,
    /// `list<int>[n]`, `list<bool>[n]` (fixed length n).
    #[serde(rename = "type")]
    pub kind: String,
    /// SI unit (`-` for none).
    pub unit: String,
    /// What it is.
    pub description: String,
}

/// What the values of channel `col` are: measured by its sensor (settings named) or clean.
fn channel_source(col: &str, sensors: Option<&Sensors>, unit: &str) -> String {
    let kind = ChannelKind::of(col);
    match sensors.map(|s| (s.of(kind), kind.field())) {
        Some((k, kind)) if *k != CLEAN => format!(
            "measured (sensors.{kind}: noise {} {unit} rms, step {} {unit}, gain sd {}, offset sd {} {unit})",
            k.noise_rms, k.resolution, k.gain_std, k.offset_std
        ),
        Some((_, kind)) => format!("clean simulator value (sensors.{kind} is all 0)"),
        None => "clean simulator value (no sensors section)".into(),
    }
}

/// The columns of the flat records of a sweep `spec` on `model` with its validated `sensors`
/// (`Sweep::sensors`), node channels at `node`, with features of `precision` (manifest order =
/// line order).
pub fn flat_columns(spec: &SweepSpec, sensors: Option<&Sensors>, model: &RotorSpec, node: usize, precision: Precision) -> Vec<Column> {
    let (nc, nd, na, orbit_points) = (model.cracks.len(), model.discs.len(), model.ambs.len(), spec.run.orbit_points);
    let c = |name: &str, kind: String, unit: &str, d: &str| Column { name: name.into(), kind, unit: unit.into(), description: d.into() };
    let real = if precision == Precision::F32 { "float32" } else { "float" };
    let lf = |n: usize| format!("list<{real}>[{n}]");
    let mut v = vec![
        c("id", "int".into(), "-", "point index in the sweep"),
        c("split", "string".into(), "-", "train | validation | test: a hash of (splits seed, id), fractions in the sweep's splits"),
        c("status", "string".into(), "-", "ok | not_steady | touchdown | diverged"),
        c("revs_to_steady", "int".into(), "rev", "revolutions integrated before the record"),
        c("failure", "string".into(), "-", "why a diverged run stopped (empty otherwise)"),
        c("touchdown", format!("list<bool>[{na}]"), "-", "journal reached the backup clearance, per AMB"),
    ];
    v.extend(param_columns(nc, nd));
    let clean = sensors.is_some_and(|s| s.clean_columns);
    for (prefix, src) in [("", sensors), ("clean_", None)] {
        if prefix == "clean_" && !clean {
            continue;
        }
        for col in channel_columns(na) {
            let u = channel_unit(&col);
            let whr = format!("{}; {}", channel_location(&col, model, node), channel_source(&col, src, u));
            v.push(c(
                &format!("{prefix}{col}_amp"),
                lf(ORDERS),
                u,
                &format!("amplitudes A_0..A_8 of A_k cos(k w t + phi_k), t = 0 at the keyphasor; A_0 is the mean (static offset); null when diverged; {whr}"),
            ));
            v.push(c(
                &format!("{prefix}{col}_phase"),
                lf(ORDERS),
                "rad",
                &format!("phases phi_0..phi_8 from the keyphasor; null when diverged; {whr}"),
            ));
            v.push(c(
                &format!("{prefix}{col}_ptp"),
                real.into(),
                u,
                &format!("peak-to-peak over the last recorded revolution (orbit size); null when diverged; {whr}"),
            ));
            if orbit_points > 0 && has_orbit(&col) {
                v.push(c(
                    &format!("{prefix}{col}_orbit"),
                    lf(orbit_points),
                    u,
                    &format!("decimated orbit: the value (static offset included) at shaft angles 2 pi j / n from the keyphasor, j = 0..n-1, over the last recorded revolution; null when diverged; {whr}"),
                ));
            }
        }
    }
    v
}

/// The columns of the flat records of `sweep` with features of `precision` ([`flat_columns`] on
/// its spec, sensors, model and node).
pub fn sweep_columns(sweep: &Sweep, precision: Precision) -> Vec<Column> {
    flat_columns(&sweep.spec, sweep.sensors.as_ref(), &sweep.rotor.spec, sweep.node, precision)
}

/// The parameter and label columns (from `n_cracks` to `gravity_scale`) of a model with `nc`
/// crack slots and `nd` discs.
pub fn param_columns(nc: usize, nd: usize) -> Vec<Column> {
    let c = |name: &str, kind: String, unit: &str, d: &str| Column { name: name.into(), kind, unit: unit.into(), description: d.into() };
    let lf = |n: usize| format!("list<float>[{n}]");
    vec![
        c("n_cracks", "int".into(), "-", "cracks in this rotor (0 healthy, 1, 2)"),
        c("class", "string".into(), "-", "target: healthy | one_crack | two_cracks"),
        c("deepest_a_over_d", "float".into(), "-", "target: the deepest crack's depth over its element's diameter (0.0 when healthy)"),
        c("psi_deg", "float".into(), "deg", "angle of CR2 from CR1 in the direction of rotation (0.0 when n_cracks < 2)"),
        c("crack_present", format!("list<bool>[{nc}]"), "-", "crack slot k holds a crack"),
        c("crack_element", format!("list<int>[{nc}]"), "-", "element of crack k, 1-based (-1 when absent)"),
        c("crack_position_m", lf(nc), "m", "crack section from the element's first node (0.0 when absent)"),
        c("crack_z_m", lf(nc), "m", "axial coordinate of the crack section from node 0 (0.0 when absent)"),
        c("crack_depth_m", lf(nc), "m", "crack depth a (0.0 when absent)"),
        c("crack_a_over_d", lf(nc), "-", "depth over the element's diameter (0.0 when absent)"),
        c(
            "crack_angle_rad",
            lf(nc),
            "rad",
            "rotor-fixed angle of the crack's mouth from the keyphasor mark, in the direction of rotation, in [0, 2 pi) (0.0 when absent)",
        ),
        c("eccentricity_m", lf(nd), "m", "unbalance eccentricity of each disc"),
        c("eccentricity_angle_rad", lf(nd), "rad", "rotor-fixed angle of each disc's unbalance from the keyphasor mark, in [0, 2 pi)"),
        c("p_scale", "float".into(), "-", "scale of every AMB's P gain"),
        c("d_scale", "float".into(), "-", "scale of every AMB's D gain"),
        c("speed_rad_s", "float".into(), "rad/s", "shaft speed"),
        c("gravity_scale", "float".into(), "-", "static load: gravity along -z as a multiple of the model's gravity"),
    ]
}
