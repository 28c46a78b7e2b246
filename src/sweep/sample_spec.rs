//! The `sample` section of a sweep file: a random, Latin-hypercube or Sobol' design over named
//! parameters (ψ; each crack's depth, element and position; each disc's eccentricity and angle;
//! gain scales; speed), with classes (healthy, one crack, two cracks) in given proportions.
//! Sample `id` is a pure function of (seed, id) ([`super::sample`]); validation names the JSON
//! path of the offending field.

use crate::draws::{Design, Distribution, Method, SOBOL_DIMS};
use crate::error::Result;
use crate::model::limits::MIN_SIMULATION_SPEED;
use crate::model::psi::{self, PSI_DEG};
use crate::model::Rotor;
use crate::sweep::point::{bad, crack_params, p_scale_rule, wrap_angle, CrackParams, Params, MAX_POINTS};
use serde::{Deserialize, Serialize};

/// The `sample` section as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SampleSpec {
    /// `random`, `lhs` or `sobol`.
    pub method: Method,
    /// Number of samples (1…10⁹).
    pub count: u64,
    /// Seed of every draw.
    pub seed: u64,
    /// Relative spacing of the speed grid (and step of the gravity-scale grid) that continuous
    /// draws snap to, in [1e-4, 0.5] (default [`DEFAULT_BASIS_STEP`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub basis_step: Option<f64>,
    /// Proportions of the classes (default: every point has the model's cracks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub classes: Option<Classes>,
    /// Distributions of the sampled parameters (a parameter left out keeps the model's value).
    #[serde(default)]
    pub params: SampleParams,
}

/// Class proportions (each in [0, 1], summing to 1).
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Classes {
    /// No crack.
    #[serde(default)]
    pub healthy: f64,
    /// CR1 only.
    #[serde(default)]
    pub one_crack: f64,
    /// CR1 and CR2.
    #[serde(default)]
    pub two_cracks: f64,
}

/// Distribution of each sampled parameter; lists have one entry per crack or per disc of the
/// model.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SampleParams {
    /// ψ [deg].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi_deg: Option<Distribution>,
    /// Depth of each crack [m] (or give `a_over_d`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_m: Option<Vec<Distribution>>,
    /// Depth of each crack over its element's diameter [-], (0, 0.5].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_over_d: Option<Vec<Distribution>>,
    /// Element of each crack (1-based; `integers`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crack_element: Option<Vec<Distribution>>,
    /// Position of each crack in its element, as a fraction of the element's length [-], [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crack_position: Option<Vec<Distribution>>,
    /// Eccentricity of each disc [m], [0, 0.1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity_m: Option<Vec<Distribution>>,
    /// Rotor-fixed angle of each crack's mouth from the keyphasor mark [deg] (CR2's only where
    /// `psi_deg` is not given: with ψ, CR2 sits at CR1's angle + ψ).
    /// `null` keeps a crack's angle (CR2's: CR1's + ψ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crack_angle_deg: Option<Vec<Option<Distribution>>>,
    /// Eccentricity angle of each disc [deg] (rotor-fixed, from the keyphasor mark).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity_angle_deg: Option<Vec<Distribution>>,
    /// P gain scale [-], [0.1, 10].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_scale: Option<Distribution>,
    /// D gain scale [-], [0.1, 10].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_scale: Option<Distribution>,
    /// Speed [rad/s]: continuous draws snap to the geometric grid of `sample.basis_step`, one
    /// reduced basis per grid value; `choice` values are run as given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_rad_s: Option<Distribution>,
    /// Static load: gravity along −z as a multiple of the model's `gravity` [-], [0, 10];
    /// continuous draws snap to steps of `sample.basis_step` (the AMB operating point, hence the
    /// basis, depends on it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_scale: Option<Distribution>,
}

/// Default relative spacing of the speed grid (and step of the gravity-scale grid) continuous
/// draws snap to: 1 % moves the modes by at most 0.5 % of the speed's share (the gyroscopic
/// split), while 100 draws over a 3:1 speed range share about 110 bases.
pub const DEFAULT_BASIS_STEP: f64 = 0.01;

/// A continuous draw `v` of `dist` snapped to its basis grid: for speed (`geometric`) the nearest
/// lo·(1+step)^j, for the gravity scale the nearest lo + j·step, kept in [lo, hi]; `choice` and
/// `integers` draws unchanged.
pub fn snap(dist: &Distribution, v: f64, step: f64, geometric: bool) -> f64 {
    if matches!(dist, Distribution::Choice(_) | Distribution::Integers(_)) {
        return v;
    }
    let (lo, hi) = dist.bounds();
    let x = if geometric {
        let j = ((v / lo).ln() / (1.0 + step).ln()).round();
        lo * (1.0 + step).powi(j as i32)
    } else {
        lo + ((v - lo) / step).round() * step
    };
    if x > hi * (1.0 + 1e-12) {
        // The grid's last value below hi (the range need not be a whole number of steps).
        if geometric {
            lo * (1.0 + step).powi(((hi / lo).ln() / (1.0 + step).ln()).floor() as i32)
        } else {
            lo + ((hi - lo) / step).floor() * step
        }
    } else {
        x.min(hi)
    }
}

/// The lowest and the highest value a draw of `dist` can take once snapped ([`snap`]), one value
/// where they are the same.
fn extremes(dist: &Distribution, step: f64, geometric: bool) -> Vec<f64> {
    let (lo, hi) = dist.bounds();
    let (a, b) = (snap(dist, lo, step, geometric), snap(dist, hi, step, geometric));
    if a == b {
        vec![a]
    } else {
        vec![a, b]
    }
}

/// A parameter's distribution and its dimension in the design.
#[derive(Debug, Clone)]
struct Dim {
    dist: Distribution,
    dim: usize,
}

/// A validated sampled design.
#[derive(Debug, Clone)]
pub struct Sampled {
    design: Design,
    count: usize,
    /// Cumulative class proportions (healthy, one crack) and its dimension.
    classes: Option<([f64; 2], usize)>,
    psi: Option<Dim>,
    depth: Vec<Option<Dim>>,
    /// Depths given as a/D.
    ratio: bool,
    element: Vec<Option<Dim>>,
    position: Vec<Option<Dim>>,
    ecc: Vec<Option<Dim>>,
    ecc_angle: Vec<Option<Dim>>,
    crack_angle: Vec<Option<Dim>>,
    p: Option<Dim>,
    d: Option<Dim>,
    speed: Option<Dim>,
    gravity: Option<Dim>,
    basis_step: f64,
}

fn check_dist(field: &str, d: &Distribution, lo: f64, hi: f64, open_lo: bool, unit: &str) -> Result<()> {
    d.check().map_err(|m| bad(field, serde_json::to_string(d).unwrap_or_default(), m))?;
    let (a, b) = d.bounds();
    let ok = (if open_lo { a > lo } else { a >= lo }) && b <= hi;
    if !ok {
        let l = if open_lo { "(" } else { "[" };
        return Err(bad(field, format!("values {a}..{b}"), format!("must stay in {l}{lo}, {hi}] {unit}")));
    }
    Ok(())
}

fn per<'a>(field: &str, list: &'a Option<Vec<Distribution>>, n: usize, what: &str) -> Result<Vec<Option<&'a Distribution>>> {
    match list {
        None => Ok(vec![None; n]),
        Some(v) if v.len() != n => Err(bad(field, v.len(), format!("must have one entry per {what} of the model ({n})"))),
        Some(v) => Ok(v.iter().map(Some).collect()),
    }
}

/// The checked class proportions of `sample.classes` on a model of `nc` cracks: the cumulative
/// thresholds [healthy, healthy + one crack], normalised so that a class of proportion 0 is
/// never drawn (x / x is exactly 1).
fn check_classes(c: &Classes, nc: usize) -> Result<[f64; 2]> {
    for (name, v) in [("healthy", c.healthy), ("one_crack", c.one_crack), ("two_cracks", c.two_cracks)] {
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            return Err(bad(&format!("sample.classes.{name}"), v, "must be a proportion in [0, 1]"));
        }
    }
    let sum = c.healthy + c.one_crack + c.two_cracks;
    if (sum - 1.0).abs() > 1e-9 {
        return Err(bad("sample.classes", sum, "the proportions must sum to 1"));
    }
    if c.one_crack > 0.0 && nc < 1 {
        return Err(bad("sample.classes.one_crack", c.one_crack, "needs a model with at least one crack"));
    }
    if c.two_cracks > 0.0 && nc < 2 {
        return Err(bad("sample.classes.two_cracks", c.two_cracks, format!("needs a model with two cracks (this one has {nc})")));
    }
    Ok([c.healthy / sum, (c.healthy + c.one_crack) / sum])
}

/// The most cracks a point of `spec` can have on a model of `nc` cracks.
fn max_cracks(spec: &SampleSpec, nc: usize) -> usize {
    match &spec.classes {
        Some(c) if c.two_cracks > 0.0 => 2,
        Some(c) if c.one_crack > 0.0 => 1,
        Some(_) => 0,
        None => nc,
    }
}

/// One optional distribution per crack or disc.
type PerItem<'a> = Vec<Option<&'a Distribution>>;

/// The checked `crack_element` distributions and the element range each crack can reach.
fn check_elements<'a>(rotor: &Rotor, p: &'a SampleParams, max_cracks: usize) -> Result<(PerItem<'a>, Vec<(usize, usize)>)> {
    let (s, n_el) = (&rotor.spec, rotor.n_elements());
    let nc = s.cracks.len();
    let el = per("sample.params.crack_element", &p.crack_element, nc, "crack")?;
    let mut reach: Vec<(usize, usize)> = Vec::new();
    for (k, e) in el.iter().enumerate() {
        let f = format!("sample.params.crack_element[{k}]");
        match e {
            Some(Distribution::Integers([a, b])) => {
                if !(*a >= 1 && *b <= n_el as i64 && a <= b) {
                    return Err(bad(&f, format!("[{a}, {b}]"), format!("must be element numbers lo <= hi in 1..={n_el} (1-based)")));
                }
                reach.push((*a as usize, *b as usize));
            }
            Some(_) => return Err(bad(&f, "not integers", "must be {\"integers\": [lo, hi]} (element numbers, 1-based)")),
            None => reach.push((s.cracks[k].element, s.cracks[k].element)),
        }
    }
    if nc >= 2 && max_cracks >= 2 && reach[0].0 == reach[0].1 && reach[1].0 == reach[1].1 && reach[0].0 == reach[1].0 {
        return Err(bad(
            "sample.params.crack_element[1]",
            reach[1].0,
            "both cracks would always share one element (one crack per element)",
        ));
    }
    Ok((el, reach))
}

/// The checked depth distributions (`depth_m`, or `a_over_d` when `ratio`), each within half the
/// thinnest element its crack can reach (`reach`).
fn check_depths<'a>(rotor: &Rotor, p: &'a SampleParams, reach: &[(usize, usize)], ratio: bool) -> Result<Vec<Option<&'a Distribution>>> {
    let s = &rotor.spec;
    let dmin = |k: usize| (reach[k].0..=reach[k].1).map(|e| rotor.element_diameter[e - 1]).fold(f64::INFINITY, f64::min);
    let mut depth = Vec::new();
    let list = if ratio { &p.a_over_d } else { &p.depth_m };
    let name = if ratio { "a_over_d" } else { "depth_m" };
    for (k, d) in per(&format!("sample.params.{name}"), list, s.cracks.len(), "crack")?.into_iter().enumerate() {
        let f = format!("sample.params.{name}[{k}]");
        match d {
            Some(d) if ratio => check_dist(&f, d, 0.0, 0.5, true, "(a/D; the strip model is valid to 0.5)")?,
            Some(d) => {
                check_dist(&f, d, 0.0, 0.5 * dmin(k), true, "m (0 < depth <= half the smallest diameter the crack's elements have)")?
            }
            None if s.cracks[k].depth > 0.5 * dmin(k) => {
                return Err(bad(
                    &format!("sample.params.crack_element[{k}]"),
                    format!("{:?}", reach[k]),
                    format!(
                        "reaches an element thinner than twice the model's depth {} m: sample depth_m or a_over_d too",
                        s.cracks[k].depth
                    ),
                ))
            }
            None => {}
        }
        depth.push(d);
    }
    Ok(depth)
}

/// The checked per-entry distributions of `list` (one per `what` of the model, `n` of them),
/// each within `lo..=hi` (`unit` in the error).
fn check_each<'a>(
    field: &str,
    list: &'a Option<Vec<Distribution>>,
    n: usize,
    what: &str,
    (lo, hi, unit): (f64, f64, &str),
) -> Result<Vec<Option<&'a Distribution>>> {
    let v = per(field, list, n, what)?;
    for (i, d) in v.iter().enumerate() {
        if let Some(d) = d {
            check_dist(&format!("{field}[{i}]"), d, lo, hi, false, unit)?;
        }
    }
    Ok(v)
}

/// The checked `crack_angle_deg` distributions (one entry or null per crack; CR2's excludes
/// `psi_deg`).
fn check_crack_angles(p: &SampleParams, nc: usize) -> Result<Vec<Option<&Distribution>>> {
    let ca: Vec<Option<&Distribution>> = match &p.crack_angle_deg {
        None => vec![None; nc],
        Some(v) if v.len() != nc => {
            return Err(bad(
                "sample.params.crack_angle_deg",
                v.len(),
                format!("must have one entry (or null) per crack of the model ({nc})"),
            ))
        }
        Some(v) => v.iter().map(Option::as_ref).collect(),
    };
    for (k, d) in ca.iter().enumerate() {
        if let Some(d) = d {
            let f = format!("sample.params.crack_angle_deg[{k}]");
            check_dist(&f, d, -3600.0, 3600.0, false, "deg")?;
            if k == 1 && p.psi_deg.is_some() {
                return Err(bad(&f, "given with psi_deg", "CR2's angle is CR1's + psi_deg: give one of them (null here)"));
            }
        }
    }
    Ok(ca)
}

/// Check the operating point's distributions (gravity, gain scales above the model's P floor,
/// speed) and `sample.basis_step`; the basis step.
fn check_operating_point(rotor: &Rotor, spec: &SampleSpec) -> Result<f64> {
    let (s, p) = (&rotor.spec, &spec.params);
    let basis_step = spec.basis_step.unwrap_or(DEFAULT_BASIS_STEP);
    if !(1e-4..=0.5).contains(&basis_step) {
        return Err(bad("sample.basis_step", basis_step, "must be in [1e-4, 0.5] (relative spacing of the basis grid)"));
    }
    if let Some(d) = &p.gravity_scale {
        check_dist("sample.params.gravity_scale", d, 0.0, 10.0, false, "(a multiple of the model's gravity)")?;
    }
    for (f, d) in [("sample.params.p_scale", &p.p_scale), ("sample.params.d_scale", &p.d_scale)] {
        if let Some(d) = d {
            check_dist(f, d, 0.1, 10.0, false, "(a scale of the model's gain)")?;
        }
    }
    if let Some(d) = &p.p_scale {
        let (lo, _) = d.bounds();
        let floor = rotor.p_scale_floor();
        if lo < floor {
            return Err(bad("sample.params.p_scale", format!("lowest value {lo}"), p_scale_rule(floor)));
        }
    }
    if let Some(d) = &p.speed_rad_s {
        check_dist("sample.params.speed_rad_s", d, MIN_SIMULATION_SPEED, 1e5, false, "rad/s")?;
    } else if s.speed < MIN_SIMULATION_SPEED {
        return Err(bad("speed", s.speed, format!("the model's speed must be >= {MIN_SIMULATION_SPEED} rad/s to simulate")));
    }
    Ok(basis_step)
}

impl Sampled {
    /// Validate `spec` against `rotor` (the sweep's model): every section checked in the file's
    /// order, then each sampled distribution given its dimension of the design.
    pub fn new(rotor: &Rotor, spec: &SampleSpec) -> Result<Self> {
        let s = &rotor.spec;
        let (nc, nd) = (s.cracks.len(), s.discs.len());
        if !(1..=MAX_POINTS as u64).contains(&spec.count) {
            return Err(bad("sample.count", spec.count, format!("must be in 1..={MAX_POINTS}")));
        }
        let classes = spec.classes.as_ref().map(|c| check_classes(c, nc)).transpose()?;
        let max_cracks = max_cracks(spec, nc);
        let p = &spec.params;
        if let Some(d) = &p.psi_deg {
            if max_cracks < 2 {
                return Err(bad(
                    "sample.params.psi_deg",
                    "given",
                    "needs points with two cracks (a model with two cracks, class two_cracks)",
                ));
            }
            check_dist("sample.params.psi_deg", d, PSI_DEG.lo, PSI_DEG.hi, PSI_DEG.lo_open, PSI_DEG.unit)?;
        }
        if p.depth_m.is_some() && p.a_over_d.is_some() {
            return Err(bad("sample.params.a_over_d", "given with depth_m", "give one of depth_m and a_over_d"));
        }
        // Elements first: the depth limits depend on the diameters they can reach.
        let (el, reach) = check_elements(rotor, p, max_cracks)?;
        let ratio = p.a_over_d.is_some();
        let depth = check_depths(rotor, p, &reach, ratio)?;
        let pos =
            check_each("sample.params.crack_position", &p.crack_position, nc, "crack", (0.0, 1.0, "(a fraction of the element's length)"))?;
        let ecc = check_each("sample.params.eccentricity_m", &p.eccentricity_m, nd, "disc", (0.0, 0.1, "m"))?;
        let ea = check_each("sample.params.eccentricity_angle_deg", &p.eccentricity_angle_deg, nd, "disc", (-3600.0, 3600.0, "deg"))?;
        let ca = check_crack_angles(p, nc)?;
        let basis_step = check_operating_point(rotor, spec)?;
        // The design's dimensions, in this order (new ones go last, so the draws of files
        // without them stay as they were).
        let mut dims = 0usize;
        let mut take = |dist: &Distribution| {
            dims += 1;
            Dim { dist: dist.clone(), dim: dims - 1 }
        };
        let classes = classes.map(|c| (c, take(&Distribution::Uniform([0.0, 1.0])).dim));
        let psi = p.psi_deg.as_ref().map(&mut take);
        let depth: Vec<Option<Dim>> = depth.into_iter().map(|d| d.map(&mut take)).collect();
        let element: Vec<Option<Dim>> = el.into_iter().map(|d| d.map(&mut take)).collect();
        let position: Vec<Option<Dim>> = pos.into_iter().map(|d| d.map(&mut take)).collect();
        let ecc: Vec<Option<Dim>> = ecc.into_iter().map(|d| d.map(&mut take)).collect();
        let ecc_angle: Vec<Option<Dim>> = ea.into_iter().map(|d| d.map(&mut take)).collect();
        let pd = p.p_scale.as_ref().map(&mut take);
        let dd = p.d_scale.as_ref().map(&mut take);
        let speed = p.speed_rad_s.as_ref().map(&mut take);
        let crack_angle: Vec<Option<Dim>> = ca.into_iter().map(|d| d.map(&mut take)).collect();
        let gravity = p.gravity_scale.as_ref().map(&mut take);
        if spec.method == Method::Sobol && dims > SOBOL_DIMS {
            return Err(bad("sample.method", "sobol", format!("{dims} sampled dimensions: sobol has {SOBOL_DIMS}; use lhs or random")));
        }
        Ok(Sampled {
            design: Design::new(spec.method, spec.seed, spec.count as u32, dims),
            count: spec.count as usize,
            classes,
            psi,
            depth,
            ratio,
            element,
            position,
            ecc,
            ecc_angle,
            crack_angle,
            p: pd,
            d: dd,
            speed,
            gravity,
            basis_step,
        })
    }

    /// The range of the sampled speed [rad/s] (None: the model's speed).
    pub fn speed_range(&self) -> Option<(f64, f64)> {
        self.speed.as_ref().map(|d| d.dist.bounds())
    }

    /// The range of the sampled gravity scale [-] (None: 1).
    pub fn gravity_range(&self) -> Option<(f64, f64)> {
        self.gravity.as_ref().map(|d| d.dist.bounds())
    }

    /// The speeds a run's bases are checked at before the first point [rad/s] (None: the
    /// model's speed): every value of a `choice` (each is run as given), else the lowest and the
    /// highest value of the geometric grid continuous draws snap to.
    pub fn speed_checks(&self) -> Option<Vec<f64>> {
        self.speed.as_ref().map(|d| match &d.dist {
            crate::draws::Distribution::Choice(v) => v.clone(),
            dist => extremes(dist, self.basis_step, true),
        })
    }

    /// The gravity scales a run's bases are checked at before the first point [-] (None: 1):
    /// the lowest and the highest value a draw can take (snapped to the grid of
    /// `sample.basis_step`). The extremes suffice: the static load is proportional to the scale,
    /// and so are the journal reactions and the static currents the AMBs need to carry it, so a
    /// scale that saturates no AMB at the highest value saturates none below it.
    pub fn gravity_checks(&self) -> Option<Vec<f64>> {
        self.gravity.as_ref().map(|d| extremes(&d.dist, self.basis_step, false))
    }

    /// Number of samples.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Sample `id`'s parameters on `rotor` (the sweep's model).
    pub fn params(&self, rotor: &Rotor, id: usize) -> Params {
        let i = id as u32;
        let val = |d: &Option<Dim>| d.as_ref().map(|d| d.dist.at(self.design.unit(i, d.dim)));
        let s = &rotor.spec;
        let n_cracks = match &self.classes {
            None => s.cracks.len(),
            Some((cum, dim)) => {
                let u = self.design.unit(i, *dim);
                if u < cum[0] {
                    0
                } else if u < cum[1] {
                    1
                } else {
                    2
                }
            }
        };
        // Elements (a draw that puts both cracks in one element moves CR2, or else CR1, to the
        // next element of its range).
        let range = |k: usize| match self.element[k].as_ref().map(|d| &d.dist) {
            Some(Distribution::Integers([a, b])) => (*a as usize, *b as usize),
            _ => (s.cracks[k].element, s.cracks[k].element),
        };
        let mut elements: Vec<usize> =
            (0..n_cracks).map(|k| val(&self.element[k]).map(|e| e as usize).unwrap_or(s.cracks[k].element)).collect();
        if n_cracks == 2 && elements[0] == elements[1] {
            let (k, (a, b)) = if range(1).1 > range(1).0 { (1, range(1)) } else { (0, range(0)) };
            elements[k] = a + (elements[k] - a + 1) % (b - a + 1);
        }
        let angle0 = self.crack_angle.first().and_then(val).map(f64::to_radians);
        let angle1 = if n_cracks == 2 { self.crack_angle.get(1).and_then(val).map(f64::to_radians) } else { None };
        let psi = match (n_cracks, angle1) {
            (2, Some(a1)) => Some((a1 - angle0.unwrap_or(s.cracks[0].angle)).to_degrees().rem_euclid(360.0)),
            (2, None) => val(&self.psi).or_else(|| crate::report::psi_of(rotor)),
            _ => None,
        };
        let cracks: Vec<CrackParams> = (0..n_cracks)
            .map(|k| {
                let c = &s.cracks[k];
                let e = elements[k];
                let len = rotor.element_length[e - 1];
                let position_m = match val(&self.position[k]) {
                    Some(f) => f * len,
                    None if e == c.element => c.position,
                    None => c.position / rotor.element_length[c.element - 1] * len,
                };
                let depth_m = match val(&self.depth[k]) {
                    Some(r) if self.ratio => r * rotor.element_diameter[e - 1],
                    Some(d) => d,
                    None => c.depth,
                };
                // CR1 as drawn (else the model's); CR2 as drawn, else CR1 + ψ when ψ is sampled or
                // CR1 moved, else the model's.
                let cr1 = angle0.unwrap_or(s.cracks[0].angle);
                let moved = self.psi.is_some() || angle0.is_some();
                let angle = match (k, angle1, psi) {
                    (0, ..) => cr1,
                    (_, Some(a), _) => a,
                    (_, None, Some(p)) if moved => psi::cr2_angle(cr1, p),
                    _ => c.angle,
                };
                crack_params(rotor, e, position_m, depth_m, angle)
            })
            .collect();
        Params {
            n_cracks,
            psi_deg: psi,
            cracks,
            eccentricity_m: (0..s.discs.len()).map(|d| val(&self.ecc[d]).unwrap_or(s.discs[d].eccentricity)).collect(),
            eccentricity_angle_rad: (0..s.discs.len())
                .map(|d| wrap_angle(val(&self.ecc_angle[d]).map(f64::to_radians).unwrap_or(s.discs[d].eccentricity_angle)))
                .collect(),
            p_scale: val(&self.p).unwrap_or(1.0),
            d_scale: val(&self.d).unwrap_or(1.0),
            speed_rad_s: self
                .speed
                .as_ref()
                .map(|d| snap(&d.dist, val(&self.speed).unwrap_or(s.speed), self.basis_step, true))
                .unwrap_or(s.speed),
            gravity_scale: self
                .gravity
                .as_ref()
                .map(|d| snap(&d.dist, val(&self.gravity).unwrap_or(1.0), self.basis_step, false))
                .unwrap_or(1.0),
        }
    }
}
