//! The sweep file (`sweeps/README.md` documents every field): which model, the run settings and
//! either a cartesian grid over named parameters or a sampled design ([`super::sampled`]). Parsed
//! with unknown fields refused, then validated with the JSON path of the offending field named in
//! the error. Points are never held in memory: [`Sweep::params`] computes point `id` alone.

use super::grid::{grid_axes, Axes, GridSpec};
use super::labels::LabelSummary;
use super::point::{bad, Params};
use crate::error::{Error, Result};
use crate::model::{parse_json, read_bounded, Rotor, DEFAULT_RIG_JSON};
use crate::reduced::basis::{MAX_MODES, MAX_STEPS_PER_REV, MIN_STEPS_PER_REV};
use crate::sensor::Sensors;
use crate::sim::crack::CrackMode;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A sweep as written in the file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name (goes into the output header).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// `"default"` (the embedded rig) or a model file path, relative to the sweep file's folder.
    #[serde(default = "default_model")]
    pub model: String,
    /// A JSON merge patch (RFC 7386) applied to the model before it is validated, e.g.
    /// `{"speed": 200.0}`.
    #[serde(default)]
    pub overrides: Option<serde_json::Value>,
    /// Run settings.
    #[serde(default)]
    pub run: RunSpec,
    /// A cartesian grid (give exactly one of `grid` and `sample`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridSpec>,
    /// A sampled design (random, Latin hypercube or Sobol', with classes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample: Option<super::sample_spec::SampleSpec>,
    /// The sensor model (absent: the clean simulator values).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<crate::sensor::SensorsSpec>,
    /// Fractions of the train / validation / test splits (absent: 80 / 10 / 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub splits: Option<super::labels::SplitsSpec>,
}

fn default_model() -> String {
    "default".into()
}

/// Run settings of every point.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSpec {
    /// Requested steps per revolution (256…65536; raised to a stable power of two).
    pub steps_per_rev: usize,
    /// Steady-state tolerance: revolution-to-revolution change over peak-to-peak [-], (0, 0.1].
    pub tolerance: f64,
    /// Revolutions always integrated before the steady-state check.
    pub min_revs: usize,
    /// Revolutions before recording at the latest (then the point is `not_steady`).
    pub max_revs: usize,
    /// Recorded revolutions (power of two, 1…64).
    pub record_revs: usize,
    /// `breathing`, `open` or `closed`.
    pub crack_mode: CrackMode,
    /// Local-force iterations per RK4 stage (1…64).
    pub crack_iterations: usize,
    /// Keep the lowest N modes (1…32); default: every mode the step integrates.
    pub modes: Option<usize>,
    /// Keep the modes up to this frequency [Hz].
    pub cutoff_hz: Option<f64>,
    /// Node of the node channels (default: the last disc).
    pub node: Option<usize>,
    /// Samples per revolution of the decimated orbits in each record (0: none; 8, 16, 32 or 64):
    /// the lateral channels (node y, z; each AMB sensor y, z) at shaft angles 2π j / P over the
    /// last recorded revolution [m].
    #[serde(skip_serializing_if = "is_zero")]
    pub orbit_points: usize,
    /// Transient revolutions that may end with a periodic restart of the slow modes (0…64,
    /// default 16; 0: none; `docs/REDUCED.md` §4). Left out of the serialized spec at its default, so the
    /// sweep hashes of files without it stay as they were.
    #[serde(skip_serializing_if = "is_default_periodic_starts")]
    pub periodic_starts: usize,
}

fn is_zero(x: &usize) -> bool {
    *x == 0
}

fn is_default_periodic_starts(x: &usize) -> bool {
    *x == crate::reduced::prepare::DEFAULT_PERIODIC_STARTS
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            steps_per_rev: 512,
            tolerance: 1e-5,
            min_revs: 4,
            max_revs: 600,
            record_revs: 4,
            crack_mode: CrackMode::Breathing,
            crack_iterations: crate::reduced::prepare::DEFAULT_ITERATIONS,
            modes: None,
            cutoff_hz: None,
            node: None,
            orbit_points: 0,
            periodic_starts: crate::reduced::prepare::DEFAULT_PERIODIC_STARTS,
        }
    }
}

/// How the points are made.
#[derive(Debug, Clone)]
pub enum Design {
    /// The grid's axes.
    Grid(Axes),
    /// A sampled design.
    Sample(Box<super::sample_spec::Sampled>),
}

impl SweepSpec {
    /// The seed of the sweep's draws: `sample.seed`, 0 for a grid (the default seed of the
    /// sensors and the splits).
    pub fn seed(&self) -> u64 {
        self.sample.as_ref().map(|s| s.seed).unwrap_or(0)
    }

    /// The validated sensor model of the `sensors` section (None: clean values).
    pub fn sensors(&self) -> Result<Option<Sensors>> {
        self.sensors.as_ref().map(|s| Sensors::new(s, self.seed())).transpose()
    }
}

/// A validated sweep: the model as run, the axes' values, and the points' count.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The file as parsed.
    pub spec: SweepSpec,
    /// The model (overrides applied, validated).
    pub rotor: Rotor,
    /// The grid's axes or the sampled design.
    pub design: Design,
    /// Node of the node channels.
    pub node: usize,
    /// The files it was read from (the sweep file, the model file): no output may be one of them.
    pub inputs: Vec<PathBuf>,
    /// The sensor model (None: clean values).
    pub sensors: Option<crate::sensor::Sensors>,
    /// The split assignment.
    pub splits: super::labels::Splits,
}

/// RFC 7386 JSON merge patch.
fn merge_patch(target: &mut serde_json::Value, patch: &serde_json::Value) {
    use serde_json::Value;
    if let Value::Object(p) = patch {
        if !target.is_object() {
            *target = Value::Object(Default::default());
        }
        let t = target.as_object_mut().expect("object");
        for (k, v) in p {
            if v.is_null() {
                t.remove(k);
            } else {
                merge_patch(t.entry(k.clone()).or_insert(Value::Null), v);
            }
        }
    } else {
        *target = patch.clone();
    }
}

/// A setting a reduced basis is built for, with the JSON paths of the sweep file that set it.
#[derive(Debug, Clone, PartialEq)]
pub struct BasisSetting {
    /// Shaft speed [rad/s].
    pub speed: f64,
    /// Its JSON path (`grid.speed_rad_s[i]`, `sample.params.speed_rad_s`, or the model's `speed`).
    pub speed_at: String,
    /// Gravity scale [-].
    pub gravity_scale: f64,
    /// Its JSON path (`grid.gravity_scale[j]`, `sample.params.gravity_scale`); None: the model's
    /// own gravity (scale 1, not swept).
    pub gravity_at: Option<String>,
}

impl Sweep {
    /// Read, parse and validate a sweep file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = read_bounded(path)?;
        let spec: SweepSpec = parse_json(&text, &path.display().to_string())?;
        let mut sweep = Self::new(spec, path.parent())?;
        sweep.inputs.insert(0, path.to_path_buf());
        Ok(sweep)
    }

    /// Validate a parsed sweep (`dir`: where relative model paths start).
    pub fn new(spec: SweepSpec, dir: Option<&Path>) -> Result<Self> {
        let mut inputs = Vec::new();
        let model_text = if spec.model == "default" {
            DEFAULT_RIG_JSON.to_string()
        } else {
            let p = PathBuf::from(&spec.model);
            let p = if p.is_relative() { dir.map(|d| d.join(&p)).unwrap_or(p) } else { p };
            inputs.push(p.clone());
            read_bounded(&p).map_err(|e| match e {
                Error::Io { cause, .. } => bad("model", &spec.model, format!("cannot read the model file {}: {cause}", p.display())),
                other => other,
            })?
        };
        crate::model::json::refuse_duplicate_keys(&model_text)
            .map_err(|message| Error::Parse { what: format!("model {}", spec.model), message })?;
        let mut value: serde_json::Value = serde_json::from_str(&model_text)
            .map_err(|e| Error::Parse { what: format!("model {}", spec.model), message: e.to_string() })?;
        if let Some(o) = &spec.overrides {
            if !o.is_object() {
                return Err(bad("overrides", o, "must be an object (a JSON merge patch of the model)"));
            }
            merge_patch(&mut value, o);
        }
        let rotor = Rotor::from_json(&value.to_string(), &format!("model {} with the sweep's overrides", spec.model))?;
        Self::with_rotor(spec, rotor, inputs)
    }

    /// Validate a parsed sweep on the model as run (`rotor`: its file read, overrides applied),
    /// e.g. from a manifest; `inputs` are the files it came from.
    pub fn with_rotor(spec: SweepSpec, rotor: Rotor, inputs: Vec<PathBuf>) -> Result<Self> {
        let r = &spec.run;
        if !(r.steps_per_rev.is_power_of_two() && (MIN_STEPS_PER_REV..=MAX_STEPS_PER_REV).contains(&r.steps_per_rev)) {
            return Err(bad(
                "run.steps_per_rev",
                r.steps_per_rev,
                format!(
                    "must be a power of two in {MIN_STEPS_PER_REV}..={MAX_STEPS_PER_REV} (raised further where the kept modes need it)"
                ),
            ));
        }
        if !(r.tolerance > 0.0 && r.tolerance <= 0.1) {
            return Err(bad("run.tolerance", r.tolerance, "must be in (0, 0.1]"));
        }
        if !(1..=100_000).contains(&r.max_revs) {
            return Err(bad("run.max_revs", r.max_revs, "must be in 1..=100000"));
        }
        if !(1..=r.max_revs).contains(&r.min_revs) {
            return Err(bad("run.min_revs", r.min_revs, format!("must be in 1..={} (run.max_revs)", r.max_revs)));
        }
        if !(r.record_revs.is_power_of_two() && r.record_revs <= 64) {
            return Err(bad("run.record_revs", r.record_revs, "must be a power of two in 1..=64"));
        }
        if !(r.orbit_points == 0
            || (r.orbit_points.is_power_of_two() && (8..=crate::reduced::kernel::ORBIT_POINTS).contains(&r.orbit_points)))
        {
            return Err(bad("run.orbit_points", r.orbit_points, "must be 0 (no orbits) or 8, 16, 32 or 64 samples per revolution"));
        }
        if !(1..=64).contains(&r.crack_iterations) {
            return Err(bad("run.crack_iterations", r.crack_iterations, "must be in 1..=64"));
        }
        if r.periodic_starts > crate::sim::restart::MAX_PERIODIC_STARTS {
            return Err(bad(
                "run.periodic_starts",
                r.periodic_starts,
                format!("must be in 0..={}", crate::sim::restart::MAX_PERIODIC_STARTS),
            ));
        }
        if let Some(m) = r.modes {
            if !(1..=MAX_MODES).contains(&m) {
                return Err(bad("run.modes", m, format!("must be in 1..={MAX_MODES}")));
            }
            if r.cutoff_hz.is_some() {
                return Err(bad("run.cutoff_hz", "given with run.modes", "give one of modes and cutoff_hz"));
            }
        }
        if let Some(f) = r.cutoff_hz {
            if !(f.is_finite() && f > 0.0 && f <= 1e6) {
                return Err(bad("run.cutoff_hz", f, "must be in (0, 1e6] Hz"));
            }
        }
        let node = r.node.unwrap_or_else(|| rotor.response_point().1);
        if node >= rotor.n_nodes() {
            return Err(bad("run.node", node, format!("must be a node index in 0..={}", rotor.n_nodes() - 1)));
        }
        let design = match (&spec.grid, &spec.sample) {
            (Some(g), None) => Design::Grid(grid_axes(&rotor, g)?),
            (None, Some(sm)) => Design::Sample(Box::new(super::sample_spec::Sampled::new(&rotor, sm)?)),
            (Some(_), Some(_)) => return Err(bad("sample", "given with grid", "give exactly one of grid and sample")),
            (None, None) => return Err(bad("grid", "missing", "give a grid or a sample")),
        };
        let sensors = spec.sensors()?;
        let splits = super::labels::Splits::new(spec.splits.as_ref().unwrap_or(&super::labels::DEFAULT_SPLITS), spec.seed())?;
        Ok(Sweep { spec, rotor, design, node, inputs, sensors, splits })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        match &self.design {
            Design::Grid(a) => a.count() as usize,
            Design::Sample(s) => s.count(),
        }
    }

    /// The (speed, gravity scale) settings whose reduced bases are built before the first point
    /// ([`crate::sweep::run::Runner::precheck`]), each with the JSON paths that set it, in the
    /// order the points meet them. A grid: every pair of its speeds and gravity scales (each is
    /// some point's basis). A sample: the extremes of each distribution (every value of a speed
    /// `choice`); the lowest speed needs the most steps per revolution (the step resolves the same
    /// fastest mode at every speed) and the highest gravity scale the largest static currents.
    pub fn basis_settings(&self) -> Vec<BasisSetting> {
        // (value, JSON path) of each speed and each gravity scale.
        type Values<P> = Vec<(f64, P)>;
        let (speeds, gravities): (Values<String>, Values<Option<String>>) = match &self.design {
            Design::Grid(a) => {
                let g = self.spec.grid.as_ref();
                let swept = g.is_some_and(|g| g.speed_rad_s.is_some());
                let at = |i: usize| if swept { format!("grid.speed_rad_s[{i}]") } else { "speed".to_string() };
                let speeds = a.speed_rad_s.iter().enumerate().map(|(i, &v)| (v, at(i))).collect();
                let scaled = g.is_some_and(|g| g.gravity_scale.is_some());
                let gravities =
                    a.gravity_scale.iter().enumerate().map(|(j, &v)| (v, scaled.then(|| format!("grid.gravity_scale[{j}]")))).collect();
                (speeds, gravities)
            }
            Design::Sample(s) => {
                let speeds = match s.speed_checks() {
                    Some(v) => v.into_iter().map(|x| (x, "sample.params.speed_rad_s".to_string())).collect(),
                    None => vec![(self.rotor.spec.speed, "speed".to_string())],
                };
                let gravities = match s.gravity_checks() {
                    Some(v) => v.into_iter().map(|x| (x, Some("sample.params.gravity_scale".to_string()))).collect(),
                    None => vec![(1.0, None)],
                };
                (speeds, gravities)
            }
        };
        let mut out = Vec::with_capacity(speeds.len() * gravities.len());
        for (gravity_scale, gravity_at) in &gravities {
            for (speed, speed_at) in &speeds {
                out.push(BasisSetting {
                    speed: *speed,
                    speed_at: speed_at.clone(),
                    gravity_scale: *gravity_scale,
                    gravity_at: gravity_at.clone(),
                });
            }
        }
        out
    }

    /// The label summary of the points `range` (computed from the design, in parallel; exact
    /// whatever the partition, since counts add and ranges are min/max).
    pub fn label_summary(&self, range: std::ops::Range<usize>) -> LabelSummary {
        use rayon::prelude::*;
        range
            .into_par_iter()
            .fold(LabelSummary::new, |mut s, id| {
                s.add(&self.params(id), self.splits.of(id));
                s
            })
            .reduce(LabelSummary::new, |mut a, b| {
                a.join(&b);
                a
            })
    }

    /// True when the sweep has no point (never: every axis has a value, a sample at least one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The parameters of point `id`: a pure function of the sweep and `id` (grid: row-major over
    /// speed, P scale, D scale, each crack's depth, each disc's eccentricity, ψ, ψ fastest;
    /// sample: draw `id` of the design).
    pub fn params(&self, id: usize) -> Params {
        match &self.design {
            Design::Grid(a) => a.params(&self.rotor, id),
            Design::Sample(s) => s.params(&self.rotor, id),
        }
    }

    /// The rotor of point `p` on the sweep's model ([`Params::rotor`]).
    pub fn rotor_of(&self, p: &Params) -> Result<Rotor> {
        p.rotor(&self.rotor)
    }

    /// The rotor of point `p` with its gain scales applied ([`Params::full_rotor`]).
    pub fn full_rotor_of(&self, p: &Params) -> Result<Rotor> {
        p.full_rotor(&self.rotor)
    }
}
