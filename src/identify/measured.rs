//! What a test rig measured, as `identify` reads it: per speed, per channel, the complex
//! harmonics 1X…8X (phases from the keyphasor mark, x(t) = Σ A_k cos(kΩt + φ_k)) and the noise
//! of each, the standard deviation σ_k of the real and of the imaginary part of harmonic kX
//! (channel units: m for probes, A for coil currents).
//!
//! Three inputs are accepted (`docs/IDENTIFY.md` § "Measured data"):
//! - the project's measured format, `{"format": "rotorsweep-measured/1", "speeds": [...]}`;
//! - a `simulate --json` document (full order or `--reduced`): clean simulator values, so the
//!   noise comes from `--noise` (and is drawn into the values with `--add-noise SEED`);
//! - dataset records of `rotorsweep run` (JSON Lines, or one record), each a speed: their
//!   values are already what the sweep's sensors report; the noise again from `--noise` (N of
//!   `--noise sensors` is `--record-samples`, the sweep's steps per revolution × recorded
//!   revolutions, 2048 by default). Only the measured channels (plain names) are read: a
//!   channel a record holds only as clean simulator values (`clean_{column}_…`,
//!   `crate::dataset::columns::channel_name`) is no measurement — refused for an AMB channel,
//!   left out (and named) for a node channel.
//!
//! 0X is read but not fitted: it carries the sensors' offsets (5 µm for a probe, 5 mA for a
//! current sensor by default), which no rotor parameter explains.

use crate::channels::channel_columns;
use crate::dataset::columns::channel_name;
use crate::error::{Error, Result};
use crate::reduced::kernel::MAX_AMBS;
use crate::report::CaseReport;
use crate::sensor::{effective_rms, Sensors, SensorsSpec};
use crate::sim::steady::RunStatus;
use crate::spectrum::Harmonic;
use num_complex::Complex64;
use serde::Deserialize;
use serde_json::Value;

/// Harmonic orders a channel carries (0X…8X).
pub const ORDERS: usize = 9;

/// One measured channel at one speed.
#[derive(Debug, Clone)]
pub struct Channel {
    /// Column name (`channel_columns`: `amb0_y`, `amb0_current_z`, `node_y`, …).
    pub column: String,
    /// Complex harmonics 0X…8X, A_k e^{iφ_k} [m, A or rad].
    pub harmonics: Vec<Complex64>,
    /// σ_k of the real and of the imaginary part of kX (index k; 0X unused) [channel units].
    pub sigma: Vec<f64>,
    /// Standard deviation of the sensor's gain error [-]: the channel reads (1 + g) × the true
    /// value with g ~ N(0, gain_std²), one g per record (speed) and channel, or per channel
    /// ([`Gains`]); the fit profiles g out against that prior. 0: the gain is known (clean
    /// simulator values).
    pub gain_std: f64,
}

/// Everything measured at one speed.
#[derive(Debug, Clone)]
pub struct Speed {
    /// Shaft speed [rad/s].
    pub speed_rad_s: f64,
    /// Channels.
    pub channels: Vec<Channel>,
}

/// How the sensors' gain errors relate across the records (speeds) of a measurement (`--gains`;
/// in the report `per-record` or `shared`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Gains {
    /// One gain error per record and channel, each its own: records from different runs or with
    /// the sensors recalibrated between them, and dataset records (the sweep draws each record's
    /// sensors on their own). The default, because it assumes nothing the records do not say.
    #[default]
    PerRecord,
    /// One gain error per channel (column), the same in every record: one rig's sensors measured
    /// at several speeds without recalibration. A sensor's calibration does not depend on the
    /// shaft speed, so the fit then has one gain where it had one per speed, and a difference
    /// between the speeds' amplitudes can no longer be taken up by the gains.
    Shared,
}

/// A measurement: one or more speeds.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The speeds.
    pub speeds: Vec<Speed>,
    /// Where the values came from: "measured", "simulate" or "dataset".
    pub source: String,
    /// Whether the noise was drawn into the values here (`--add-noise`).
    pub noise_added: bool,
    /// Channels [`Measured::select`] left out because a fitted harmonic has no noise level, once
    /// each, in order.
    pub left_out: Vec<String>,
    /// Whether a channel's gain error is one per record or shared by the records.
    pub gains: Gains,
    /// Node channels a dataset record holds only as clean simulator values (`clean_` columns, as
    /// `node_torsion` under the default sensors), not read, once each, in order: left out by
    /// `--channels all`, refused when named.
    pub clean_only: Vec<String>,
}

/// True when every fitted harmonic (1X…8X) of noise `sigma` is weighted: σ finite and > 0 (σ = 0
/// would give it infinite weight).
fn weighted(sigma: &[f64]) -> bool {
    sigma.iter().skip(1).all(|x| x.is_finite() && *x > 0.0)
}

/// How the noise of inputs that carry none is set (`--noise`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Noise {
    /// The default sensor model of the datasets (`crate::sensor`): σ_k = σ_eff √(2/N) with N the
    /// samples of the record (steps per revolution × recorded revolutions).
    Sensors,
    /// A fraction of each channel's 1X amplitude (the same σ for every order of the channel).
    Fraction(f64),
}

impl Noise {
    /// Parse `--noise`: `sensors` or `fraction:F` with 0 < F ≤ 1.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let bad = || "must be `sensors` or `fraction:F` with 0 < F <= 1 (e.g. fraction:0.01)".to_string();
        if s == "sensors" {
            return Ok(Noise::Sensors);
        }
        let f: f64 = s.strip_prefix("fraction:").ok_or_else(bad)?.parse().map_err(|_| bad())?;
        if f > 0.0 && f <= 1.0 {
            Ok(Noise::Fraction(f))
        } else {
            Err(bad())
        }
    }
}

/// The measured format's channel entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileChannel {
    amplitude: Vec<f64>,
    phase_rad: Vec<f64>,
    noise_std: NoiseStd,
    #[serde(default)]
    gain_std: f64,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum NoiseStd {
    One(f64),
    PerOrder(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpeed {
    speed_rad_s: f64,
    channels: std::collections::BTreeMap<String, FileChannel>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileMeasured {
    format: String,
    speeds: Vec<FileSpeed>,
}

/// The format tag of the measured format.
pub const FORMAT: &str = "rotorsweep-measured/1";

pub(super) fn harmonics_of(amp: &[f64], phase: &[f64]) -> Vec<Complex64> {
    amp.iter().zip(phase).map(|(&a, &p)| Complex64::from_polar(a, p)).collect()
}

/// The datasets' default sensor of a channel.
fn default_sensor(column: &str) -> crate::sensor::SensorSpec {
    *Sensors::new(&SensorsSpec::default(), 0).expect("the default sensors are valid").of(crate::channels::ChannelKind::of(column))
}

/// The noise σ_k of a channel without one, from `noise` (`samples`: N of the record).
pub(super) fn sigma_of(column: &str, h: &[Complex64], noise: Noise, samples: usize) -> Vec<f64> {
    match noise {
        Noise::Sensors => vec![effective_rms(&default_sensor(column)) * (2.0 / samples as f64).sqrt(); ORDERS],
        Noise::Fraction(f) => vec![f * h[1].norm(); ORDERS],
    }
}

/// The gain error of a channel without one, from `noise`: the default sensor's `gain_std` for
/// `sensors` (2 % for a probe, 0.5 % for a current sensor), none for a fraction (clean values).
pub(super) fn gain_std_of(column: &str, noise: Noise) -> f64 {
    match noise {
        Noise::Sensors => default_sensor(column).gain_std,
        Noise::Fraction(_) => 0.0,
    }
}

/// The largest gain error a channel may be given (the sensor model's bound).
pub const MAX_GAIN_STD: f64 = 0.5;

/// Check a channel's gain error std `g` (`field`: the flag or JSON path that gave it).
pub fn check_gain_std(field: &str, g: f64) -> Result<()> {
    if g.is_finite() && (0.0..=MAX_GAIN_STD).contains(&g) {
        Ok(())
    } else {
        Err(bad(field, g, &format!("must be in [0, {MAX_GAIN_STD}] (the std of the sensor's relative gain error)")))
    }
}

pub(super) fn bad(field: impl Into<String>, value: impl ToString, why: &str) -> Error {
    Error::invalid(field, value, why.to_string())
}

/// The largest harmonic amplitude a channel may have, by its unit: 0.01 m (20 times an AMB's
/// nominal gap of 0.5 mm: no rotor on its bearings moves more), 100 A (25 times the default
/// rig's largest coil current), 2π rad. Above it a value is a unit or typing error, not a
/// measurement.
fn max_amplitude(column: &str) -> f64 {
    match crate::channels::channel_unit(column) {
        "A" => 100.0,
        "rad" => std::f64::consts::TAU,
        _ => 0.01,
    }
}

/// Check the amplitude `a` of harmonic `k` of `column` (`field`: its JSON path, made only for
/// the error): finite, at most [`max_amplitude`] in size, and ≥ 0 from 1X on (a phase carries
/// their sign; 0X is the signed mean, e.g. a journal's static sag under gravity).
pub(super) fn check_amplitude(field: impl FnOnce() -> String, column: &str, k: usize, a: f64) -> Result<()> {
    let (max, unit) = (max_amplitude(column), crate::channels::channel_unit(column));
    if a.is_finite() && a.abs() <= max && (k == 0 || a >= 0.0) {
        return Ok(());
    }
    Err(bad(
        field(),
        format!("{a:e}"),
        &format!("must be in [0, {max}] {unit} from 1X on (a phase carries the sign), 0X (the signed mean) in [-{max}, {max}] {unit}"),
    ))
}

/// Check a speed [rad/s] (`field` names it): > 0 and at most the model's bound.
pub(super) fn check_speed(field: &str, w: f64) -> Result<()> {
    let max = crate::model::limits::SPEED.hi;
    if w.is_finite() && w > 0.0 && w <= max {
        Ok(())
    } else {
        Err(bad(field, format!("{w:e}"), &format!("must be a speed in (0, {max:e}] rad/s")))
    }
}

/// Read the document `v` of `what` (the file name) as a `T`; an error names the file, the JSON
/// path of the field that is missing or wrong and why (`m.json: speeds[0]`: missing field
/// "channels").
fn typed<T: serde::de::DeserializeOwned>(v: Value, what: &str) -> Result<T> {
    serde_path_to_error::deserialize(v).map_err(|e| {
        let path = e.path().to_string();
        Error::invalid(format!("{what}: {path}"), "", e.into_inner().to_string())
    })
}

/// Parse the measured format (`what`: the file name, for errors).
fn parse_file(v: Value, what: &str) -> Result<Vec<Speed>> {
    let f: FileMeasured = typed(v, what)?;
    if f.format != FORMAT {
        return Err(bad("format", &f.format, &format!("must be \"{FORMAT}\"")));
    }
    let mut speeds = Vec::new();
    for (i, s) in f.speeds.iter().enumerate() {
        let at = format!("speeds[{i}]");
        check_speed(&format!("{at}.speed_rad_s"), s.speed_rad_s)?;
        let mut channels = Vec::new();
        let known = channel_columns(MAX_AMBS);
        for (name, c) in &s.channels {
            let at = format!("{at}.channels.{name}");
            if !known.contains(name) {
                return Err(bad(
                    at.clone(),
                    name,
                    "is no channel: amb{i}_y, amb{i}_z, amb{i}_current_y, amb{i}_current_z (i the AMB, from 0), node_y, node_z, node_axial, node_torsion",
                ));
            }
            for (key, list) in [("amplitude", &c.amplitude), ("phase_rad", &c.phase_rad)] {
                if list.len() != ORDERS {
                    return Err(bad(format!("{at}.{key}"), format!("{} values", list.len()), "needs 9 values (0X…8X)"));
                }
            }
            if let Some(k) = c.phase_rad.iter().position(|x| !x.is_finite()) {
                return Err(bad(format!("{at}.phase_rad[{k}]"), c.phase_rad[k], "must be finite [rad]"));
            }
            for (k, &a) in c.amplitude.iter().enumerate() {
                check_amplitude(|| format!("{at}.amplitude[{k}]"), name, k, a)?;
            }
            let sigma = match &c.noise_std {
                NoiseStd::One(s) => vec![*s; ORDERS],
                NoiseStd::PerOrder(v) if v.len() == ORDERS => v.clone(),
                NoiseStd::PerOrder(v) => return Err(bad(format!("{at}.noise_std"), v.len(), "one number, or 9 (0X…8X)")),
            };
            if !weighted(&sigma) {
                return Err(bad(
                    format!("{at}.noise_std"),
                    format!("{sigma:?}"),
                    "must be > 0 (the std of the real and imaginary parts of each harmonic, channel units)",
                ));
            }
            check_gain_std(&format!("{at}.gain_std"), c.gain_std)?;
            channels.push(Channel {
                column: name.clone(),
                harmonics: harmonics_of(&c.amplitude, &c.phase_rad),
                sigma,
                gain_std: c.gain_std,
            });
        }
        speeds.push(Speed { speed_rad_s: s.speed_rad_s, channels });
    }
    Ok(speeds)
}

/// The harmonics 0X…8X of one list of a `simulate --json` position (`at`: its JSON path, for
/// errors; `None`: the list is absent). Every order 0…8 exactly once, each amplitude checked as a
/// measured one ([`check_amplitude`]).
fn sim_list(list: Option<&[Harmonic]>, at: &str, column: &str) -> Result<Vec<Complex64>> {
    let list = list.ok_or_else(|| bad(at, "", "must be a list of harmonics"))?;
    let mut h = vec![Complex64::new(0.0, 0.0); ORDERS];
    let mut seen = [false; ORDERS];
    for (i, e) in list.iter().enumerate() {
        let k = e.order;
        if !(k < ORDERS && !seen[k] && e.phase.is_finite()) {
            // The entry as JSON for the message, through a `Value` (keys sorted).
            let shown = serde_json::to_value(e).map(|v| v.to_string()).unwrap_or_default();
            return Err(bad(
                format!("{at}[{i}]"),
                shown,
                "each harmonic needs an order 0…8 not given before, and a finite amplitude and phase",
            ));
        }
        check_amplitude(|| format!("{at}[{i}].amplitude"), column, k, e.amplitude)?;
        seen[k] = true;
        h[k] = Complex64::from_polar(e.amplitude, e.phase);
    }
    if let Some(k) = seen.iter().position(|x| !x) {
        return Err(bad(at, format!("{} harmonics", list.len()), &format!("must give every order 0…8 once ({k}X is missing)")));
    }
    Ok(h)
}

/// Parse a `simulate --json` document (`what`: the file name, for errors), read as the
/// [`CaseReport`] `simulate` writes: a steady run's speed, its record's size (N = steps per
/// revolution × recorded revolutions, for `--noise sensors`) and its positions, the node first
/// (`node_*` columns), then each AMB (`amb{a}_*`, with its control current).
fn parse_simulate(v: Value, what: &str, noise: Noise) -> Result<Vec<Speed>> {
    let doc: CaseReport = typed(v, what)?;
    check_speed("speed_rad_s", doc.speed_rad_s)?;
    if doc.status != RunStatus::Ok {
        return Err(bad(
            "status",
            format!("\"{}\"", doc.status.as_str()),
            "must be \"ok\": a run that is not steady or diverged is no measurement",
        ));
    }
    // The status is the summary; the flags behind it must agree (a document edited or cut).
    for (field, value, want) in
        [("steady", doc.steady, true), ("stats.touchdown", doc.stats.touchdown, false), ("stats.diverged", doc.stats.diverged, false)]
    {
        if value != want {
            return Err(bad(
                field,
                value,
                &format!("must be {want}: a run that is not steady, touched down or diverged is no measurement"),
            ));
        }
    }
    let samples = doc.steps_per_rev * doc.record_revs;
    let mut channels = Vec::new();
    let mut push = |column: String, list: Option<&Vec<Harmonic>>, at: String| -> Result<()> {
        let h = sim_list(list.map(Vec::as_slice), &at, &column)?;
        let sigma = sigma_of(&column, &h, noise, samples);
        let gain_std = gain_std_of(&column, noise);
        channels.push(Channel { column, harmonics: h, sigma, gain_std });
        Ok(())
    };
    for (i, p) in doc.positions.iter().enumerate() {
        let at = format!("positions[{i}]");
        if i == 0 {
            for (key, col, list) in [
                ("horizontal", "node_y", Some(&p.horizontal)),
                ("vertical", "node_z", Some(&p.vertical)),
                ("axial", "node_axial", p.axial.as_ref()),
                ("torsional", "node_torsion", p.torsional.as_ref()),
            ] {
                push(col.into(), list, format!("{at}.{key}"))?;
            }
        } else {
            let a = i - 1;
            let c = p.control_current.as_ref();
            push(format!("amb{a}_y"), Some(&p.horizontal), format!("{at}.horizontal"))?;
            push(format!("amb{a}_z"), Some(&p.vertical), format!("{at}.vertical"))?;
            push(format!("amb{a}_current_y"), c.map(|c| &c.horizontal), format!("{at}.control_current.horizontal"))?;
            push(format!("amb{a}_current_z"), c.map(|c| &c.vertical), format!("{at}.control_current.vertical"))?;
        }
    }
    Ok(vec![Speed { speed_rad_s: doc.speed_rad_s, channels }])
}

/// Read `text` (from `what`): the measured format, a `simulate --json` document or dataset
/// records; `noise` sets σ where the input carries none, and a fraction overrides a measured
/// file's (`samples`: N of a dataset record).
pub fn parse(text: &str, what: &str, noise: Option<Noise>, samples: usize) -> Result<Measured> {
    let need = |src: &str| {
        noise.ok_or_else(|| {
            Error::invalid(
                "--noise",
                "(none)",
                format!("{what} is a {src} without noise levels: give --noise sensors or --noise fraction:F"),
            )
        })
    };
    let first: Option<Value> = serde_json::from_str(text).ok();
    // A key given twice would be read as its last value: refused, in a document or a line.
    let dup = |t: &str, at: String| crate::model::json::refuse_duplicate_keys(t).map_err(|e| bad(at, "", &e));
    if first.is_some() {
        dup(text, what.to_string())?;
    }
    let mut clean_only = Vec::new();
    let (speeds, source) = match first {
        Some(v) if v.get("format").is_some() => {
            let mut speeds = parse_file(v, what)?;
            if let Some(n @ Noise::Fraction(_)) = noise {
                // `--noise fraction:F` overrides the file's noise levels.
                for c in speeds.iter_mut().flat_map(|s| s.channels.iter_mut()) {
                    c.sigma = sigma_of(&c.column, &c.harmonics, n, samples);
                }
            }
            (speeds, "measured")
        }
        Some(v) if v.get("positions").is_some() => (parse_simulate(v, what, need("simulate document")?)?, "simulate"),
        Some(v) if v.get("speed_rad_s").is_some() && v.get("status").is_some() => {
            (vec![super::record::parse_record(&v, 1, need("dataset record")?, samples, &mut clean_only)?], "dataset")
        }
        Some(_) => {
            return Err(bad(
                what,
                "a JSON document",
                "is none of the inputs: the measured format (with \"format\": \"rotorsweep-measured/1\"), a simulate --json document (with \"positions\") or a dataset record (with \"speed_rad_s\" and \"status\")",
            ))
        }
        None => {
            let mut speeds = Vec::new();
            for (i, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
                let v: Value = serde_json::from_str(line).map_err(|e| {
                    bad(
                        format!("{what}: line {}", i + 1),
                        "",
                        &format!("is not JSON ({e}); expected the measured format, a simulate --json document or dataset records"),
                    )
                })?;
                dup(line, format!("{what}: line {}", i + 1))?;
                if v.get("format").is_some() || v.get("positions").is_some() {
                    return Err(bad(
                        format!("{what}: line {}", i + 1),
                        "a measured or simulate document",
                        "JSON Lines hold dataset records; give each measured or simulate document as a file of its own (--measured A --measured B)",
                    ));
                }
                speeds.push(super::record::parse_record(&v, i + 1, need("dataset")?, samples, &mut clean_only)?);
            }
            (speeds, "dataset")
        }
    };
    check(&speeds, what)?;
    Ok(Measured { speeds, source: source.into(), noise_added: false, left_out: Vec::new(), gains: Gains::PerRecord, clean_only })
}

fn check(speeds: &[Speed], what: &str) -> Result<()> {
    if speeds.is_empty() {
        return Err(bad(what, "", "holds no speed"));
    }
    // Each speed was checked where it was read, named as its input names it ([`check_speed`]).
    Ok(())
}

impl Measured {
    /// Keep only the channels `keep` says (by column name); with `noiseless_out`, leave out
    /// those with a fitted harmonic without noise (no sensor model gives one, as for
    /// `node_torsion` of a simulate document under `--noise sensors`, or a fraction of a 1X that
    /// is zero) and those the records hold only as clean values ([`Measured::clean_only`]), and
    /// name them in [`Measured::left_out`]. An error when no channel is left, or when a kept
    /// channel has a harmonic without noise or is there only as clean values.
    pub fn select(&mut self, keep: &dyn Fn(&str) -> bool, flag: &str, noiseless_out: bool) -> Result<()> {
        // A channel held only as clean values is no measurement: `all` leaves it out (named),
        // a list that names it is refused.
        for c in self.clean_only.iter().filter(|c| keep(c)) {
            if !noiseless_out {
                return Err(bad(
                    flag,
                    c,
                    &format!(
                        "the dataset records hold {c} only as clean simulator values ({}_...; its sensor in the sweep's `sensors` section is all 0, as sensors.torsion by default, or there is none): not a measurement, so it is not fitted; leave it out",
                        channel_name(c, true)
                    ),
                ));
            }
            if !self.left_out.contains(c) {
                self.left_out.push(c.clone());
            }
        }
        for (i, s) in self.speeds.iter_mut().enumerate() {
            s.channels.retain(|c| keep(&c.column));
            if noiseless_out {
                let left_out = &mut self.left_out;
                s.channels.retain(|c| {
                    let w = weighted(&c.sigma);
                    if !w && !left_out.contains(&c.column) {
                        left_out.push(c.column.clone());
                    }
                    w
                });
            }
            if s.channels.is_empty() {
                return Err(Error::invalid(flag, "", format!("leaves no channel at {} rad/s", s.speed_rad_s)));
            }
            if let Some(c) = s.channels.iter().find(|c| !weighted(&c.sigma)) {
                return Err(bad(
                    format!("speeds[{i}].channels.{}", c.column),
                    "noise 0",
                    "every fitted harmonic needs a noise > 0 (no sensor model gives node_torsion one, and a channel without 1X has no fraction noise): leave it out with --channels, where `all` leaves out such channels",
                ));
            }
        }
        Ok(())
    }

    /// Refuse (naming `flag`) a simulate document or dataset records without one of the AMB
    /// channels of a model with `n_ambs` AMBs: `simulate` and `run` write them all, so one
    /// without is cut or edited (fewer channels are fitted with `--channels`). A measured-format
    /// file gives what its rig has.
    pub fn require_amb_channels(&self, n_ambs: usize, flag: &str, what: &str) -> Result<()> {
        if self.source == "measured" {
            return Ok(());
        }
        let kind = if self.source == "simulate" { "simulate document" } else { "dataset record" };
        let want = channel_columns(n_ambs);
        for s in &self.speeds {
            if let Some(c) = want.iter().find(|c| c.starts_with("amb") && !s.channels.iter().any(|h| &h.column == *c)) {
                return Err(Error::invalid(
                    flag,
                    what,
                    format!(
                        "is a {kind} without {c} at {} rad/s, which every one of the model's {n_ambs} AMBs gives: a cut or edited file is no measurement (fit fewer channels with --channels)",
                        s.speed_rad_s
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Set every channel's gain error (`--gain-std`).
    pub fn set_gain_std(&mut self, gain_std: f64) {
        for c in self.speeds.iter_mut().flat_map(|s| s.channels.iter_mut()) {
            c.gain_std = gain_std;
        }
    }

    /// Index of each record's channels among the measurement's distinct columns, in order of
    /// first appearance: `[s][c]` (the first record's channels are 0, 1, …).
    pub fn column_index(&self) -> Vec<Vec<usize>> {
        let mut names: Vec<&str> = Vec::new();
        let mut out = Vec::with_capacity(self.speeds.len());
        for s in &self.speeds {
            let mut row = Vec::with_capacity(s.channels.len());
            for ch in &s.channels {
                let i = names.iter().position(|n| *n == ch.column).unwrap_or_else(|| {
                    names.push(&ch.column);
                    names.len() - 1
                });
                row.push(i);
            }
            out.push(row);
        }
        out
    }

    /// Share each channel's gain error across the records (`--gains shared`; `flag` names it in
    /// the error): every record must give a channel the same `gain_std`, its one prior.
    pub fn share_gains(&mut self, flag: &str) -> Result<()> {
        let index = self.column_index();
        let mut first: Vec<Option<(f64, f64)>> = Vec::new();
        for (s, row) in self.speeds.iter().zip(&index) {
            for (ch, &i) in s.channels.iter().zip(row) {
                first.resize(first.len().max(i + 1), None);
                match first[i] {
                    None => first[i] = Some((ch.gain_std, s.speed_rad_s)),
                    Some((g, w)) if g != ch.gain_std => {
                        return Err(Error::invalid(
                            flag,
                            "shared",
                            format!(
                                "needs one gain_std per channel, but {} has {g} at {w} rad/s and {} at {} rad/s (give --gain-std, or per-record gains)",
                                ch.column, ch.gain_std, s.speed_rad_s
                            ),
                        ))
                    }
                    Some(_) => {}
                }
            }
        }
        self.gains = Gains::Shared;
        Ok(())
    }

    /// Draw the sensors into the values (seeded; for synthetic measurements from clean simulator
    /// output), as the datasets' sensor model does: each channel's harmonics kX (k ≥ 1) are
    /// scaled by 1 + g with g ~ N(0, gain_std²), then each of Re and Im gets an independent
    /// N(0, σ_k²). Per record each channel draws its own g; with [`Gains::Shared`] a channel's g
    /// is one draw in every record, with the `gain_std` of the first record that holds it (the
    /// first record's channels draw as they do per record), the white noise still each record's
    /// own.
    pub fn add_noise(&mut self, seed: u64) {
        let index = self.column_index();
        let shared = self.gains == Gains::Shared;
        let first_std: Vec<f64> = self.column_firsts().iter().map(|&(s, c)| self.speeds[s].channels[c].gain_std).collect();
        for (i, s) in self.speeds.iter_mut().enumerate() {
            for (c, ch) in s.channels.iter_mut().enumerate() {
                let ch_id = (i * 64 + c) as u64;
                let (gain_id, std) = if shared { (index[i][c] as u64, first_std[index[i][c]]) } else { (ch_id, ch.gain_std) };
                // Slot 0 (no harmonic uses it: kX takes 2k and 2k + 1).
                let gain = 1.0 + std * crate::sensor::normal(seed, 0x1de_0000, gain_id, 0);
                for k in 1..ORDERS {
                    ch.harmonics[k] *= gain;
                    let slot = 2 * k as u64;
                    let re = ch.sigma[k] * crate::sensor::normal(seed, 0x1de_0000, ch_id, slot);
                    let im = ch.sigma[k] * crate::sensor::normal(seed, 0x1de_0000, ch_id, slot + 1);
                    ch.harmonics[k] += Complex64::new(re, im);
                }
            }
        }
        self.noise_added = true;
    }

    /// Add the speeds of `other` (a second file); the sources are joined.
    pub fn join(&mut self, other: Measured) {
        if other.source != self.source {
            self.source = format!("{}+{}", self.source, other.source);
        }
        self.speeds.extend(other.speeds);
        for c in other.clean_only {
            if !self.clean_only.contains(&c) {
                self.clean_only.push(c);
            }
        }
    }

    /// Number of fitted real data: 2 per channel and order 1…8, every speed.
    pub fn data_count(&self) -> usize {
        self.speeds.iter().map(|s| s.channels.len() * 2 * (ORDERS - 1)).sum()
    }

    /// Number of weighted residuals (`fit::residuals`): the data and one prior term per channel
    /// whose gain is fitted.
    pub fn residual_count(&self) -> usize {
        self.data_count() + self.gain_priors().len()
    }

    /// The channels whose gain is fitted, one `(speed, channel)` each per prior term of the
    /// residuals: every record's with `gain_std > 0`, or with [`Gains::Shared`] each column's first.
    pub fn gain_priors(&self) -> Vec<(usize, usize)> {
        let fitted = |&(s, c): &(usize, usize)| self.speeds[s].channels[c].gain_std > 0.0;
        match self.gains {
            Gains::PerRecord => {
                self.speeds.iter().enumerate().flat_map(|(s, sp)| (0..sp.channels.len()).map(move |c| (s, c))).filter(fitted).collect()
            }
            Gains::Shared => self.column_firsts().into_iter().filter(fitted).collect(),
        }
    }

    /// Per distinct column ([`Measured::column_index`]), the `(speed, channel)` of the first
    /// record that holds it: whose `gain_std` a shared gain takes.
    pub fn column_firsts(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for (s, row) in self.column_index().iter().enumerate() {
            for (c, &i) in row.iter().enumerate() {
                if i == out.len() {
                    out.push((s, c));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two records (speeds) of two channels, unit harmonics, no white noise (σ = 0), gain σ 0.02.
    fn two_records() -> Measured {
        let ch = |column: &str| Channel {
            column: column.into(),
            harmonics: vec![Complex64::new(1.0, 0.0); ORDERS],
            sigma: vec![0.0; ORDERS],
            gain_std: 0.02,
        };
        let speed = |w: f64| Speed { speed_rad_s: w, channels: vec![ch("amb0_y"), ch("amb0_z")] };
        Measured {
            speeds: vec![speed(100.0), speed(250.0)],
            source: "test".into(),
            noise_added: false,
            left_out: Vec::new(),
            gains: Gains::PerRecord,
            clean_only: Vec::new(),
        }
    }

    #[test]
    fn shared_gains_are_one_draw_per_channel() {
        // With σ = 0 the drawn value of kX is the gain itself. Per record the four gains are
        // four draws; shared, each channel's is one draw in both records, the first record's as
        // it draws per record (so a one-speed measurement is drawn alike either way).
        let gain = |m: &Measured, s: usize, c: usize| m.speeds[s].channels[c].harmonics[2].re;
        let mut per = two_records();
        per.add_noise(7);
        let mut shared = two_records();
        shared.share_gains("--gains").unwrap();
        shared.add_noise(7);
        for c in 0..2 {
            assert_ne!(gain(&per, 0, c), gain(&per, 1, c));
            assert_eq!(gain(&shared, 0, c), gain(&shared, 1, c));
            assert_eq!(gain(&shared, 0, c), gain(&per, 0, c));
        }
        assert_ne!(gain(&shared, 0, 0), gain(&shared, 0, 1));
        // One prior term per fitted gain: four per record, two shared.
        assert_eq!((per.gain_priors().len(), shared.gain_priors().len()), (4, 2));
        // A channel given two priors cannot share one gain.
        let mut mixed = two_records();
        mixed.speeds[1].channels[0].gain_std = 0.01;
        let err = mixed.share_gains("--gains").unwrap_err().to_string();
        assert!(err.contains("--gains") && err.contains("amb0_y"), "{err}");
    }
}
