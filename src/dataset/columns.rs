//! The column schema of a flat record, as the manifest lists it: every column's name, type, SI
//! unit and description (where each channel is measured and by which sensor), in line order;
//! and the one rule that names a channel's columns ([`written_channels`]): a measured channel
//! under its plain name, a clean one (simulator values) only under a `clean_` name.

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

/// The prefix of every column that holds clean simulator values: the project's rule is "clean
/// simulator values only under a `clean_` name", so a model trained on the plain names sees
/// measurements only.
pub const CLEAN_PREFIX: &str = "clean_";

/// The column-name prefix of channel `col` ([`channel_columns`]): `clean_{col}` when its values
/// are clean simulator values, else `col` (what its sensor measured). The one naming rule of the
/// writers (manifest, JSON Lines, Parquet) and the readers (`identify`).
pub fn channel_name(col: &str, clean: bool) -> String {
    if clean {
        format!("{CLEAN_PREFIX}{col}")
    } else {
        col.to_string()
    }
}

/// True when channel `col`'s values in the records of a sweep with `sensors` are the clean
/// simulator values: the sweep has no `sensors` section, or the channel's sensor is [`CLEAN`]
/// (all four fields 0, as the default `sensors.torsion`; `crate::sensor::measure` then passes
/// the value through untouched).
pub fn is_clean(col: &str, sensors: Option<&Sensors>) -> bool {
    sensors.is_none_or(|s| *s.of(ChannelKind::of(col)) == CLEAN)
}

/// One channel as a flat record writes it: its columns `{name}_amp`, `{name}_phase`,
/// `{name}_ptp` (and `{name}_orbit`).
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenChannel {
    /// The channel ([`channel_columns`]: `node_y`, `amb0_current_z`, …).
    pub channel: String,
    /// Its index in [`channel_columns`] (and in a record's feature lists).
    pub index: usize,
    /// Its columns' name prefix ([`channel_name`]).
    pub name: String,
    /// Its values are the clean simulator values.
    pub clean: bool,
    /// Its values are the clean copy of a measured channel (`sensors.clean_columns`: read from
    /// `Record::clean`), not the record's channel values (`Record::channels`).
    pub copy: bool,
}

/// The channels of the flat records of a model with `n_ambs` AMBs and the validated `sensors`,
/// in column order: every channel in [`channel_columns`] order, a measured one under its plain
/// name and a clean one (no sensors section, or its sensor [`CLEAN`]) in its place under its
/// `clean_` name; then, with `sensors.clean_columns`, the clean copy `clean_{ch}` of each
/// measured channel, in the same order (a clean channel is not written twice).
pub fn written_channels(n_ambs: usize, sensors: Option<&Sensors>) -> Vec<WrittenChannel> {
    let columns = channel_columns(n_ambs);
    let written = |index: usize, col: &String, clean: bool, copy: bool| WrittenChannel {
        channel: col.clone(),
        index,
        name: channel_name(col, clean),
        clean,
        copy,
    };
    let mut v: Vec<WrittenChannel> = columns.iter().enumerate().map(|(i, c)| written(i, c, is_clean(c, sensors), false)).collect();
    if sensors.is_some_and(|s| s.clean_columns) {
        v.extend(columns.iter().enumerate().filter(|(_, c)| !is_clean(c, sensors)).map(|(i, c)| written(i, c, true, true)));
    }
    v
}

/// What the values of the written channel `w` are (`unit`: its unit): measured by its sensor of
/// `sensors` (settings named) or clean (and why).
fn channel_source(w: &WrittenChannel, sensors: Option<&Sensors>, unit: &str) -> String {
    let kind = ChannelKind::of(&w.channel);
    let field = kind.field();
    match sensors {
        _ if w.copy => format!("clean simulator value (sensors.clean_columns: the clean copy of the measured {})", w.channel),
        None => "clean simulator value (no sensors section)".into(),
        Some(_) if w.clean => format!("clean simulator value (sensors.{field} is all 0: no sensor measures it)"),
        Some(s) => {
            let k = s.of(kind);
            format!(
                "measured (sensors.{field}: noise {} {unit} rms, step {} {unit}, gain sd {}, offset sd {} {unit})",
                k.noise_rms, k.resolution, k.gain_std, k.offset_std
            )
        }
    }
}

/// The columns of the flat records of a sweep `spec` on `model` with its validated `sensors`
/// (`Sweep::sensors`), node channels at `node`, with features of `precision` (manifest order =
/// line order; the channels as [`written_channels`] names and orders them).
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
    for w in written_channels(na, sensors) {
        let (col, name) = (&w.channel, &w.name);
        let u = channel_unit(col);
        let whr = format!("{}; {}", channel_location(col, model, node), channel_source(&w, sensors, u));
        v.push(c(
            &format!("{name}_amp"),
            lf(ORDERS),
            u,
            &format!("amplitudes A_0..A_8 of A_k cos(k w t + phi_k), t = 0 at the keyphasor; A_0 is the mean (static offset); null when diverged; {whr}"),
        ));
        v.push(c(
            &format!("{name}_phase"),
            lf(ORDERS),
            "rad",
            &format!("phases phi_0..phi_8 from the keyphasor; null when diverged; {whr}"),
        ));
        v.push(c(
            &format!("{name}_ptp"),
            real.into(),
            u,
            &format!("peak-to-peak over the last recorded revolution (orbit size); null when diverged; {whr}"),
        ));
        if orbit_points > 0 && has_orbit(col) {
            v.push(c(
                &format!("{name}_orbit"),
                lf(orbit_points),
                u,
                &format!("decimated orbit: the value (static offset included) at shaft angles 2 pi j / n from the keyphasor, j = 0..n-1, over the last recorded revolution; null when diverged; {whr}"),
            ));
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
