//! Every setting that can fail at some point of a sweep is checked before the first point
//! (issue 38, defect 8): a grid or sampled gravity scale whose static load saturates an AMB is
//! refused by `run` (JSON Lines and Parquet) and `validate` with exit 2, naming the sweep's JSON
//! path (`grid.gravity_scale[j]`, `sample.params.gravity_scale`) and the largest scale that
//! holds, and nothing is written: no data, no partial, no journal, no lock.

use super::*;

/// `fast()`'s transients over two ψ values and the gravity scales `gravity` (a grid).
fn grid(gravity: Value) -> Value {
    let mut s = fast();
    s["grid"] = json!({"psi_deg": [0.0, 90.0], "gravity_scale": gravity});
    s
}

/// `fast()`'s transients over six draws of the gravity scale from `gravity`.
fn sampled(gravity: Value) -> Value {
    let mut s = fast();
    s.as_object_mut().unwrap().remove("grid");
    s["sample"] = json!({"method": "random", "count": 6, "seed": 1, "params": {"gravity_scale": gravity}});
    s
}

/// `run` (both file formats, one point per chunk so that chunks would be committed before the
/// bad scale) and `validate` refuse `s` naming `path`, and leave the folder as it was.
fn refused_everywhere(name: &str, s: &Value, path: &str) {
    let d = scratch(name);
    write(&d, "s.json", s);
    let before = names(&d);
    for args in [
        vec!["run", "s.json", "--out", "d.jsonl", "-q", "--chunk-points", "1"],
        vec!["run", "s.json", "--out", "d.parquet", "-q", "--chunk-points", "1"],
        vec!["validate", "s.json", "--samples", "2"],
    ] {
        let err = refused(&d, &args, &format!("`{path}`"));
        assert!(err.contains("saturates AMB") && err.contains("at most"), "{args:?}: says why and what holds: {err}");
        assert!(!err.contains("invalid input: `ambs["), "{args:?}: the sweep's field is named, not the model's: {err}");
        assert_eq!(names(&d), before, "{args:?}: nothing written (no data, partial, journal or lock)");
    }
}

/// Defect 8: a grid gravity scale that saturates an AMB was found only when its chunk came:
/// the earlier chunks committed, then exit 2 naming the model's `ambs[1] (MB2)`, an unfinishable
/// partial file left; `validate` named the model field too.
#[test]
fn a_grid_gravity_scale_that_saturates_an_amb_is_refused_before_the_first_point() {
    refused_everywhere("precheck-grid", &grid(json!([1.0, 2.0, 9.5])), "grid.gravity_scale[2]");
}

/// Defect 8: a sampled gravity scale is checked at its distribution's extremes (the static load
/// is proportional to the scale): the top of the range saturating an AMB is refused up front.
#[test]
fn a_sampled_gravity_scale_that_saturates_an_amb_is_refused_before_the_first_point() {
    refused_everywhere("precheck-sampled", &sampled(json!({"uniform": [0.5, 9.0]})), "sample.params.gravity_scale");
}

/// Defect 8: the refusal's "at most" is the largest scale that holds: a grid up to just below it
/// runs, and its scale is in every record.
#[test]
fn the_scale_the_refusal_names_as_the_largest_runs() {
    let d = scratch("precheck-largest");
    write(&d, "bad.json", &grid(json!([1.0, 9.5])));
    let err = refused(&d, &["run", "bad.json", "--out", "bad.jsonl", "-q"], "`grid.gravity_scale[1]`");
    let most: f64 = err.split("at most ").nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap();
    assert!(most > 1.0 && most < 9.5, "{err}");
    write(&d, "good.json", &grid(json!([1.0, most])));
    ok(&d, &["run", "good.json", "--out", "good.jsonl", "-q"]);
    let text = std::fs::read_to_string(d.join("good.jsonl")).unwrap();
    let scales: Vec<f64> = text.lines().map(|l| serde_json::from_str::<Value>(l).unwrap()["gravity_scale"].as_f64().unwrap()).collect();
    assert_eq!(scales, vec![1.0, 1.0, most, most]);
}
