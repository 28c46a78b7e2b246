//! Dataset records as `identify` reads them (`super::measured::parse`): one JSON Lines line of
//! `rotorsweep run` is one speed, its measured channels under their plain names
//! (`{column}_amp`, `{column}_phase`). A channel the record holds only as clean simulator values
//! (`clean_{column}_…`, named by `crate::dataset::columns::channel_name`: the sweep had no
//! `sensors` section, or that channel's sensor is all 0) is no measurement: an AMB channel is
//! refused (the record is clean values, fitted from a `simulate --json` document instead), a
//! node channel (`node_torsion` under the default sensors) is not read and is named in
//! [`super::measured::Measured::clean_only`].

use super::measured::{bad, check_amplitude, check_speed, gain_std_of, harmonics_of, sigma_of, Channel, Noise, Speed, ORDERS};
use crate::channels::channel_columns;
use crate::dataset::columns::channel_name;
use crate::error::{Error, Result};
use crate::reduced::kernel::MAX_AMBS;
use serde_json::Value;

/// The error for a dataset record (`at`: its line) whose AMB channel `name` is there only as
/// clean simulator values (`clean_{name}_amp`): the sweep had no `sensors` section, or the
/// channel's sensor is all 0. Fitting those as a measurement would fit noiseless values with a
/// noise model they never went through, so they are refused; clean values are fitted from a
/// `simulate --json` document, whose noise `--noise` states (and `--add-noise` draws).
pub(super) fn clean_record(at: &str, name: &str) -> Error {
    let clean = channel_name(name, true);
    let field = crate::channels::ChannelKind::of(name).field();
    bad(
        format!("{at}: {name}_amp"),
        format!("(only {clean}_amp)"),
        &format!(
            "the record holds clean simulator values ({clean}_...), not measurements: give the sweep a `sensors` section (\"sensors\": {{}} takes the default sensor model, docs/DATASETS.md) in which sensors.{field} is not all 0, and run it again; clean values are fitted from a simulate --json document with --noise"
        ),
    )
}

/// Parse one dataset record (a JSON Lines line of `rotorsweep run`: flat `{column}_amp` and
/// `{column}_phase` lists, the speed in `speed_rad_s`): its measured channels, and the node
/// channels it holds only as clean simulator values (not read; pushed to `clean_only` where not
/// there yet). An AMB channel held only as clean values is refused: the record is no
/// measurement ([`clean_record`]).
pub(super) fn parse_record(v: &Value, line: usize, noise: Noise, samples: usize, clean_only: &mut Vec<String>) -> Result<Speed> {
    let at = format!("line {line}");
    if v["status"].as_str() != Some("ok") {
        return Err(bad(
            format!("{at}: status"),
            v["status"].to_string(),
            "must be \"ok\": a record that is not steady or diverged is no measurement",
        ));
    }
    let speed = v["speed_rad_s"].as_f64().ok_or_else(|| bad(format!("{at}: speed_rad_s"), "", "a record has its speed"))?;
    check_speed(&format!("{at}: speed_rad_s"), speed)?;
    let mut channels = Vec::new();
    for name in channel_columns(MAX_AMBS) {
        let nums = |key: String| -> Result<Option<Vec<f64>>> {
            let Some(l) = v.get(&key) else { return Ok(None) };
            let list = l.as_array().map(|l| l.iter().filter_map(Value::as_f64).collect::<Vec<f64>>());
            match list {
                Some(x) if x.len() == ORDERS && x.iter().all(|y| y.is_finite()) => Ok(Some(x)),
                _ => Err(bad(format!("{at}: {key}"), l.to_string(), "must be a list of 9 finite numbers (0X…8X)")),
            }
        };
        let (a, p) = match (nums(format!("{name}_amp"))?, nums(format!("{name}_phase"))?) {
            (Some(a), Some(p)) => (a, p),
            (None, None) => {
                let clean = channel_name(&name, true);
                if ["amp", "phase"].iter().any(|s| v.get(format!("{clean}_{s}")).is_some()) {
                    if name.starts_with("amb") {
                        return Err(clean_record(&at, &name));
                    }
                    if !clean_only.contains(&name) {
                        clean_only.push(name);
                    }
                }
                continue;
            }
            (a, _) => {
                let (has, lacks) = if a.is_some() { ("amp", "phase") } else { ("phase", "amp") };
                return Err(bad(
                    format!("{at}: {name}_{lacks}"),
                    "(missing)",
                    &format!("{name}_{has} is given: a channel needs both lists"),
                ));
            }
        };
        for (k, &x) in a.iter().enumerate() {
            check_amplitude(|| format!("{at}: {name}_amp[{k}]"), &name, k, x)?;
        }
        let h = harmonics_of(&a, &p);
        let sigma = sigma_of(&name, &h, noise, samples);
        let gain_std = gain_std_of(&name, noise);
        channels.push(Channel { column: name, harmonics: h, sigma, gain_std });
    }
    if channels.is_empty() {
        return Err(bad(at, "", "holds no channel (`{column}_amp` and `{column}_phase` lists)"));
    }
    Ok(Speed { speed_rad_s: speed, channels })
}

#[cfg(test)]
mod tests {
    use super::super::measured::{parse, Noise};
    use serde_json::{json, Map, Value};

    /// A dataset record at 100 rad/s whose channels `measured` are under their plain names and
    /// `clean` only under `clean_` names (9 unit amplitudes, zero phases each).
    fn record(measured: &[&str], clean: &[&str]) -> String {
        let mut o = Map::new();
        o.insert("status".into(), json!("ok"));
        o.insert("speed_rad_s".into(), json!(100.0));
        for (names, prefix) in [(measured, ""), (clean, "clean_")] {
            for c in names {
                o.insert(format!("{prefix}{c}_amp"), json!(vec![1e-6; 9]));
                o.insert(format!("{prefix}{c}_phase"), json!(vec![0.0; 9]));
            }
        }
        Value::Object(o).to_string()
    }

    #[test]
    fn clean_only_channels_are_no_measurement() {
        let noise = Some(Noise::Fraction(0.01));
        // An AMB channel only as clean values (a sweep without sensors): refused, naming it.
        let err = parse(&record(&[], &["amb0_y", "node_torsion"]), "r.jsonl", noise, 2048).unwrap_err().to_string();
        assert!(err.contains("line 1: amb0_y_amp") && err.contains("clean simulator values") && err.contains("sensors"), "{err}");
        // The node torsion only as clean values (the default sensors): not read; `all` leaves it
        // out and names it, a list that names it is refused, one without it does not see it.
        let text = record(&["amb0_y", "node_y"], &["node_torsion", "amb0_y"]);
        let mut m = parse(&text, "r.jsonl", noise, 2048).unwrap();
        assert_eq!(m.clean_only, ["node_torsion"]);
        let cols = |m: &super::super::measured::Measured| m.speeds[0].channels.iter().map(|c| c.column.clone()).collect::<Vec<_>>();
        assert_eq!(cols(&m), ["node_y", "amb0_y"], "the clean copy of amb0_y is not read");
        m.select(&|_| true, "--channels", true).unwrap();
        assert_eq!(m.left_out, ["node_torsion"]);
        let mut m = parse(&text, "r.jsonl", noise, 2048).unwrap();
        let err = m.select(&|c| c == "amb0_y" || c == "node_torsion", "--channels", false).unwrap_err().to_string();
        assert!(err.contains("--channels") && err.contains("clean_node_torsion"), "{err}");
        let mut m = parse(&text, "r.jsonl", noise, 2048).unwrap();
        m.select(&|c| c == "amb0_y", "--channels", false).unwrap();
        assert_eq!(cols(&m), ["amb0_y"]);
    }
}
