//! The grid design: a sweep file's `grid` section ([`GridSpec`]), its axes (lists, or ranges with `step` or
//! `count`), checked with the JSON path of the offending value named, and grid point `id`
//! computed alone from them (row-major, ψ fastest).

use super::point::MAX_POINTS;
use super::point::{bad, check_range, crack_params, p_scale_rule, wrap_angle, Params};
use crate::error::Result;
use crate::model::limits::MIN_SIMULATION_SPEED;
use crate::model::{psi, Rotor};
use serde::{Deserialize, Serialize};

/// The grid: each axis a list of values, `{"from", "to", "step"}` or `{"from", "to", "count"}`;
/// an axis left out keeps the model's value.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Angle ψ of the second crack from the first [deg], positive in the direction of rotation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi_deg: Option<serde_json::Value>,
    /// Depth of each crack [m], one axis per crack (0 < a ≤ D/2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth_m: Option<Vec<serde_json::Value>>,
    /// Unbalance eccentricity of each disc [m], one axis per disc (0…0.1 m, the model's limit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eccentricity_m: Option<Vec<serde_json::Value>>,
    /// Scale of every AMB's P gain [-] (0.1…10).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_scale: Option<serde_json::Value>,
    /// Scale of every AMB's D gain [-] (0.1…10).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d_scale: Option<serde_json::Value>,
    /// Speed [rad/s] (each speed has its own reduced basis).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_rad_s: Option<serde_json::Value>,
    /// Static load: gravity along −z as a multiple of the model's `gravity` [-] (0…10; each value
    /// has its own reduced basis: the AMB operating point depends on it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_scale: Option<serde_json::Value>,
}

/// The values of every axis (a one-value axis for what is not swept).
#[derive(Debug, Clone)]
pub struct Axes {
    /// ψ [deg] (empty: the model has fewer than two cracks).
    pub psi_deg: Vec<f64>,
    /// Per crack.
    pub depth_m: Vec<Vec<f64>>,
    /// Per disc.
    pub eccentricity_m: Vec<Vec<f64>>,
    /// P scale.
    pub p_scale: Vec<f64>,
    /// D scale.
    pub d_scale: Vec<f64>,
    /// Speed.
    pub speed_rad_s: Vec<f64>,
    /// Gravity scale (the slowest axis).
    pub gravity_scale: Vec<f64>,
}

/// Most values one axis may have.
const MAX_AXIS: usize = 100_000;

/// The values of an axis: a list, or a range with `step` or `count`.
fn axis(field: &str, v: &serde_json::Value) -> Result<Vec<f64>> {
    use serde_json::Value;
    let num =
        |f: &str, x: &Value| -> Result<f64> { x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| bad(f, x, "must be a finite number")) };
    let vals = match v {
        Value::Array(a) => a.iter().enumerate().map(|(i, x)| num(&format!("{field}[{i}]"), x)).collect::<Result<Vec<_>>>()?,
        Value::Object(o) => {
            for k in o.keys() {
                if !["from", "to", "step", "count"].contains(&k.as_str()) {
                    return Err(bad(&format!("{field}.{k}"), k, "unknown field: a range has from, to and step or count"));
                }
            }
            let get = |k: &str| o.get(k).map(|x| num(&format!("{field}.{k}"), x)).transpose();
            let (Some(from), Some(to)) = (get("from")?, get("to")?) else {
                return Err(bad(field, v, "a range needs from and to (and step or count)"));
            };
            match (get("step")?, o.get("count")) {
                (Some(step), None) => {
                    if to < from {
                        return Err(bad(&format!("{field}.to"), to, format!("must be >= from ({from}) in a step range")));
                    }
                    if step <= 0.0 {
                        return Err(bad(&format!("{field}.step"), step, "must be > 0"));
                    }
                    // from, from + step, … up to `to`, the last kept when within a relative 1e-9
                    // of `to` (0.1…0.3 by 0.1 ends at 0.3, not 0.30000000000000004).
                    let k = (to - from) / step;
                    let n = (k * (1.0 + 1e-9) + 1e-9).floor() + 1.0;
                    if !(n.is_finite() && n <= MAX_AXIS as f64) {
                        let n = if n < 1e15 { format!("{n}") } else { format!("{n:.3e}") };
                        return Err(bad(
                            &format!("{field}.step"),
                            format!("{step:e}"),
                            format!("gives {n} values from {from:e} to {to:e}: at most {MAX_AXIS}"),
                        ));
                    }
                    let n = n as usize;
                    let snap = 1e-9 * to.abs().max(step);
                    (0..n)
                        .map(|i| {
                            let x = from + step * i as f64;
                            if (x - to).abs() <= snap || x > to {
                                to
                            } else {
                                x
                            }
                        })
                        .collect()
                }
                (None, Some(c)) => {
                    let n = c
                        .as_u64()
                        .filter(|&n| (1..=MAX_AXIS as u64).contains(&n))
                        .ok_or_else(|| bad(&format!("{field}.count"), c, format!("must be an integer in 1..={MAX_AXIS}")))?
                        as usize;
                    if n == 1 {
                        vec![from]
                    } else {
                        // Both ends exactly as written; between them never past either end.
                        let (lo, hi) = (from.min(to), from.max(to));
                        (0..n)
                            .map(|i| if i == n - 1 { to } else { (from + (to - from) * i as f64 / (n - 1) as f64).clamp(lo, hi) })
                            .collect()
                    }
                }
                _ => return Err(bad(field, v, "a range needs exactly one of step and count")),
            }
        }
        other => return Err(bad(field, other, "must be a list of numbers or a range {\"from\", \"to\", \"step\" | \"count\"}")),
    };
    if vals.is_empty() {
        return Err(bad(field, "[]", "must have at least one value"));
    }
    if vals.len() > MAX_AXIS {
        return Err(bad(field, vals.len(), format!("at most {MAX_AXIS} values")));
    }
    Ok(vals)
}

/// The axes of a grid on `rotor` (validated).
pub fn grid_axes(rotor: &Rotor, g: &GridSpec) -> Result<Axes> {
    let s = &rotor.spec;
    let psi_deg = match &g.psi_deg {
        Some(v) => {
            if s.cracks.len() < 2 {
                return Err(bad("grid.psi_deg", v, format!("needs a model with two cracks (this one has {})", s.cracks.len())));
            }
            let a = axis("grid.psi_deg", v)?;
            for (i, &x) in a.iter().enumerate() {
                psi::check(format!("grid.psi_deg[{i}]"), x)?;
            }
            a
        }
        None => crate::report::psi_of(rotor).into_iter().collect(),
    };
    let depth_m = match &g.depth_m {
        Some(list) => {
            if list.len() != s.cracks.len() {
                return Err(bad("grid.depth_m", list.len(), format!("must have one axis per crack of the model ({})", s.cracks.len())));
            }
            let mut out = Vec::new();
            for (k, v) in list.iter().enumerate() {
                let f = format!("grid.depth_m[{k}]");
                let a = axis(&f, v)?;
                let half = 0.5 * rotor.element_diameter[s.cracks[k].element - 1];
                check_range(&f, &a, 0.0, half, true, "m (0 < depth <= half the shaft diameter, a/D <= 0.5)")?;
                out.push(a);
            }
            out
        }
        None => s.cracks.iter().map(|c| vec![c.depth]).collect(),
    };
    let eccentricity_m = match &g.eccentricity_m {
        Some(list) => {
            if list.len() != s.discs.len() {
                return Err(bad(
                    "grid.eccentricity_m",
                    list.len(),
                    format!("must have one axis per disc of the model ({})", s.discs.len()),
                ));
            }
            let mut out = Vec::new();
            for (d, v) in list.iter().enumerate() {
                let f = format!("grid.eccentricity_m[{d}]");
                let a = axis(&f, v)?;
                check_range(&f, &a, 0.0, 0.1, false, "m")?;
                out.push(a);
            }
            out
        }
        None => s.discs.iter().map(|d| vec![d.eccentricity]).collect(),
    };
    let scale = |f: &str, v: &Option<serde_json::Value>| -> Result<Vec<f64>> {
        match v {
            Some(v) => {
                let a = axis(f, v)?;
                check_range(f, &a, 0.1, 10.0, false, "(a scale of the model's gain)")?;
                Ok(a)
            }
            None => Ok(vec![1.0]),
        }
    };
    let p_scale = scale("grid.p_scale", &g.p_scale)?;
    let floor = rotor.p_scale_floor();
    if let Some((i, &x)) = p_scale.iter().enumerate().find(|(_, &x)| x < floor) {
        return Err(bad(&format!("grid.p_scale[{i}]"), x, p_scale_rule(floor)));
    }
    let d_scale = scale("grid.d_scale", &g.d_scale)?;
    let speed_rad_s = match &g.speed_rad_s {
        Some(v) => {
            let a = axis("grid.speed_rad_s", v)?;
            check_range("grid.speed_rad_s", &a, MIN_SIMULATION_SPEED, 1e5, false, "rad/s")?;
            if a.len() > 1000 {
                return Err(bad("grid.speed_rad_s", a.len(), "at most 1000 speeds (each builds a reduced basis)"));
            }
            a
        }
        None => {
            if s.speed < MIN_SIMULATION_SPEED {
                return Err(bad("speed", s.speed, format!("the model's speed must be >= {MIN_SIMULATION_SPEED} rad/s to simulate")));
            }
            vec![s.speed]
        }
    };
    let gravity_scale = match &g.gravity_scale {
        Some(v) => {
            let a = axis("grid.gravity_scale", v)?;
            check_range("grid.gravity_scale", &a, 0.0, 10.0, false, "(a multiple of the model's gravity)")?;
            if a.len() > 1000 {
                return Err(bad("grid.gravity_scale", a.len(), "at most 1000 values (each builds a reduced basis)"));
            }
            a
        }
        None => vec![1.0],
    };
    let axes = Axes { psi_deg, depth_m, eccentricity_m, p_scale, d_scale, speed_rad_s, gravity_scale };
    let n = axes.count();
    if n > MAX_POINTS as u128 {
        return Err(bad("grid", n, format!("expands to more than {MAX_POINTS} points")));
    }
    Ok(axes)
}

impl Axes {
    /// The parameters of grid point `id` on `rotor` (the sweep's model).
    pub fn params(&self, rotor: &Rotor, id: usize) -> Params {
        let a = self;
        // The gravity scale is the slowest axis (first), so grids without it keep their ids.
        let mut sizes: Vec<usize> = vec![a.gravity_scale.len(), a.speed_rad_s.len(), a.p_scale.len(), a.d_scale.len()];
        sizes.extend(a.depth_m.iter().map(Vec::len));
        sizes.extend(a.eccentricity_m.iter().map(Vec::len));
        sizes.push(a.psi_deg.len().max(1));
        let mut idx = vec![0; sizes.len()];
        let mut r = id;
        for k in (0..sizes.len()).rev() {
            idx[k] = r % sizes[k];
            r /= sizes[k];
        }
        let nc = a.depth_m.len();
        let s = &rotor.spec;
        let psi_deg = a.psi_deg.get(idx[sizes.len() - 1]).copied();
        let cracks = s
            .cracks
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let angle = match (k, psi_deg) {
                    (1, Some(psi)) => psi::cr2_angle(s.cracks[0].angle, psi),
                    _ => c.angle,
                };
                crack_params(rotor, c.element, c.position, a.depth_m[k][idx[4 + k]], angle)
            })
            .collect();
        Params {
            n_cracks: s.cracks.len(),
            psi_deg,
            cracks,
            eccentricity_m: a.eccentricity_m.iter().enumerate().map(|(d, v)| v[idx[4 + nc + d]]).collect(),
            eccentricity_angle_rad: s.discs.iter().map(|d| wrap_angle(d.eccentricity_angle)).collect(),
            p_scale: a.p_scale[idx[2]],
            d_scale: a.d_scale[idx[3]],
            speed_rad_s: a.speed_rad_s[idx[1]],
            gravity_scale: a.gravity_scale[idx[0]],
        }
    }

    /// Number of points of the grid.
    pub fn count(&self) -> u128 {
        let mut n: u128 =
            (self.gravity_scale.len() * self.speed_rad_s.len() * self.p_scale.len() * self.d_scale.len() * self.psi_deg.len().max(1))
                as u128;
        for v in self.depth_m.iter().chain(&self.eccentricity_m) {
            n = n.saturating_mul(v.len() as u128);
        }
        n
    }
}
