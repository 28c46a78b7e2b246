//! The seed paper's study on the default rig (its section 4): steady state of the two-crack rotor
//! for ψ = 0°, 90°, 180°, 270° ([`PAPER_PSI`]), run in parallel on the available cores, and what
//! `paper` writes of it into its output folder: a summary JSON (the four [`CaseReport`]s), a text
//! table of the harmonic amplitudes ([`table`]), the recorded time series as CSV
//! ([`timeseries_csv`]) and pictures (orbits of D2, spectra of horizontal, vertical, axial and
//! torsional motion, axial and torsional time histories) as PNG and SVG. The folder is a
//! [`StagedDir`]: complete or not at all.

use crate::error::{Error, Result};
use crate::model::dof::{index, TX, UX, UY, UZ};
use crate::model::Rotor;
use crate::plot::{self, Series};
use crate::report::{configure, render_case, run_case, CaseReport, MAX_ORDER};
use crate::sim::steady::{RunStatus, SteadyOptions, SteadyRun};
use crate::staged_dir::StagedDir;
use serde::Serialize;
use std::path::Path;

/// The paper's angles between the cracks [deg].
pub const PAPER_PSI: [f64; 4] = [0.0, 90.0, 180.0, 270.0];

#[derive(Debug, Serialize)]
struct Summary<'a> {
    schema_version: u32,
    study: &'static str,
    psi_convention: &'static str,
    units: &'static str,
    cases: &'a [CaseReport],
}

fn row(run: &SteadyRun, d: usize) -> Vec<f64> {
    run.record.row(d).iter().copied().collect()
}

/// Terminal table: D2 harmonic amplitudes 1X…4X per ψ and direction, in µm and µrad.
pub fn table(cases: &[CaseReport]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "D2 harmonic amplitudes, steady state (µm for displacements, µrad for torsion)");
    let _ = writeln!(s, "{:>6} {:>11} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8}", "psi", "direction", "1X", "2X", "3X", "4X", "2X/1X", "3X/1X");
    for c in cases {
        let Some(p) = c.positions.first() else {
            let _ = writeln!(s, "{:>6} {:>11}", format!("{:.0}", c.psi_deg.unwrap_or(0.0)), "DIVERGED");
            continue;
        };
        let dirs = [
            ("horizontal", &p.horizontal),
            ("vertical", &p.vertical),
            ("axial", p.axial.as_ref().unwrap()),
            ("torsion", p.torsional.as_ref().unwrap()),
        ];
        for (name, h) in dirs {
            let a: Vec<f64> = h.iter().map(|x| x.amplitude * 1e6).collect();
            let _ = writeln!(
                s,
                "{:>6} {:>11} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>8.3} {:>8.3}",
                format!("{:.0}", c.psi_deg.unwrap_or(0.0)),
                name,
                a[1],
                a[2],
                a[3],
                a[4],
                a[2] / a[1],
                a[3] / a[1]
            );
        }
    }
    s
}

/// The recorded steady-state time series of one case as CSV (loads straight into pandas):
/// time, shaft angle, then D2 y/z/axial/torsion and every AMB's y/z, SI units in the header.
pub fn timeseries_csv(rotor: &Rotor, run: &SteadyRun) -> String {
    use std::fmt::Write;
    let (name, node) = rotor.response_point();
    let mut cols = vec![
        (format!("{name}_y_m"), index(node, UY)),
        (format!("{name}_z_m"), index(node, UZ)),
        (format!("{name}_axial_m"), index(node, UX)),
        (format!("{name}_torsion_rad"), index(node, TX)),
    ];
    for a in &rotor.spec.ambs {
        cols.push((format!("{}_y_m", a.name), index(a.node, UY)));
        cols.push((format!("{}_z_m", a.name), index(a.node, UZ)));
    }
    let mut s = String::from("t_s,shaft_angle_rad");
    for (c, _) in &cols {
        s.push(',');
        s.push_str(c);
    }
    s.push('\n');
    let n = run.samples_per_rev;
    for k in 0..run.record.ncols() {
        let _ = write!(s, "{:.9e},{:.9e}", k as f64 * run.dt, std::f64::consts::TAU * (k % n) as f64 / n as f64);
        for (_, d) in &cols {
            let _ = write!(s, ",{:.12e}", run.record[(*d, k)]);
        }
        s.push('\n');
    }
    s
}

fn plots(dir: &Path, rotor: &Rotor, runs: &[(CaseReport, SteadyRun)]) -> Result<()> {
    let (name, node) = rotor.response_point();
    let um = 1e6;
    let mut overlay = Vec::new();
    for (c, r) in runs {
        let psi = c.psi_deg.unwrap_or(0.0);
        let (y, z) = (row(r, index(node, UY)), row(r, index(node, UZ)));
        let (my, mz) = (y.iter().sum::<f64>() / y.len() as f64, z.iter().sum::<f64>() / z.len() as f64);
        // One revolution of the (periodic) record, about the mean position.
        let n = r.samples_per_rev;
        let pts: Vec<(f64, f64)> = (0..=n).map(|k| ((y[k % n] - my) * um, (z[k % n] - mz) * um)).collect();
        let s = Series { label: format!("psi = {psi:.0} deg"), points: pts };
        plot::orbit(
            &dir.join(format!("orbit_{}_psi{:03.0}", name, psi)),
            &format!("{name} orbit about its mean, psi = {psi:.0} deg (dot: shaft angle 0)"),
            "horizontal y [µm]",
            "vertical z [µm]",
            std::slice::from_ref(&s),
        )?;
        overlay.push(s);
    }
    plot::orbit(
        &dir.join(format!("orbit_{name}_all")),
        &format!("{name} orbits about the mean (dot: shaft angle 0)"),
        "horizontal y [µm]",
        "vertical z [µm]",
        &overlay,
    )?;
    for (label, dof, unit, scale) in
        [("horizontal", UY, "µm", um), ("vertical", UZ, "µm", um), ("axial", UX, "µm", um), ("torsional", TX, "µrad", um)]
    {
        let panels: Vec<(String, Vec<f64>)> = runs
            .iter()
            .map(|(c, r)| {
                let h = crate::spectrum::harmonics(&row(r, index(node, dof)), r.revs, MAX_ORDER);
                (format!("psi = {:.0} deg", c.psi_deg.unwrap_or(0.0)), h.iter().map(|x| x.amplitude * scale).collect())
            })
            .collect();
        plot::harmonic_panels(
            &dir.join(format!("spectrum_{name}_{label}")),
            &format!("{name} {label} motion: harmonic amplitudes"),
            &format!("amplitude [{unit}]"),
            &panels,
        )?;
    }
    for (label, dof, unit) in [("axial", UX, "µm"), ("torsion", TX, "µrad")] {
        let series: Vec<Series> = runs
            .iter()
            .map(|(c, r)| {
                let v = row(r, index(node, dof));
                let m = v.iter().sum::<f64>() / v.len() as f64;
                Series {
                    label: format!("psi = {:.0} deg", c.psi_deg.unwrap_or(0.0)),
                    points: v.iter().enumerate().map(|(k, &x)| (k as f64 * r.dt, (x - m) * um)).collect(),
                }
            })
            .collect();
        plot::lines(
            &dir.join(format!("time_{name}_{label}")),
            &format!("{name} {label} motion about its mean, steady state"),
            "time from a whole revolution [s]",
            &format!("{label} [{unit}]"),
            &series,
        )?;
    }
    Ok(())
}

/// The study's rotors: `base` with CR2 turned to each ψ of [`PAPER_PSI`] from CR1 (refused
/// unless `base` has exactly two cracks).
pub fn rotors(base: &Rotor) -> Result<Vec<Rotor>> {
    if base.spec.cracks.len() != 2 {
        return Err(Error::invalid(
            "cracks",
            format!("{} crack(s)", base.spec.cracks.len()),
            "the paper's study needs a model with exactly two cracks (CR2 is turned to psi = 0, 90, 180, 270 deg from CR1)",
        ));
    }
    PAPER_PSI.iter().map(|&p| configure(base, Some(p), None)).collect()
}

/// Run every rotor's case (`opt`, at its response point) on the available cores, one thread per
/// core, the results in the order of `rotors`.
pub fn run_cases(rotors: &[Rotor], opt: &SteadyOptions) -> Result<Vec<(CaseReport, SteadyRun)>> {
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(rotors.len());
    let mut results: Vec<Option<Result<(CaseReport, SteadyRun)>>> = (0..rotors.len()).map(|_| None).collect();
    std::thread::scope(|s| {
        let chunks: Vec<Vec<usize>> = (0..threads).map(|t| (t..rotors.len()).step_by(threads).collect()).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|idx| {
                s.spawn(move || idx.into_iter().map(|i| (i, run_case(&rotors[i], opt, rotors[i].response_point().1))).collect::<Vec<_>>())
            })
            .collect();
        for h in handles {
            for (i, r) in h.join().expect("worker thread") {
                results[i] = Some(r);
            }
        }
    });
    results.into_iter().map(|r| r.expect("every case ran")).collect()
}

/// What the study wrote: the cases' reports and the text of `table.txt` (also what `paper`
/// prints).
pub struct Written {
    /// The cases, in the order of [`PAPER_PSI`].
    pub reports: Vec<CaseReport>,
    /// Each case's text ([`render_case`]), then the [`table`].
    pub text: String,
}

/// Write the study of `runs` (of rotor `base`) into `out`: `summary.json`, `table.txt`, a
/// `timeseries_psiNNN.csv` per case that did not diverge, and, with `with_plots`, the pictures.
/// Every write error names the output folder's flag and the user's path, not the hidden staging
/// folder; `out` is not committed here.
pub fn write(out: &StagedDir, base: &Rotor, runs: Vec<(CaseReport, SteadyRun)>, with_plots: bool) -> Result<Written> {
    let reports: Vec<CaseReport> = runs.iter().map(|r| r.0.clone()).collect();
    let summary = Summary {
        schema_version: 2,
        study: "seed paper section 4: steady state of the two-crack rotor on AMBs for psi = 0, 90, 180, 270 deg",
        psi_convention: "psi = angle of CR2's mouth from CR1's, positive in the direction of rotation (about +x, from +y toward +z)",
        units: "SI: displacements m, torsion rad, phases rad, speed rad/s, time s",
        cases: &reports,
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::Numerical(e.to_string()))?;
    let text: String = reports.iter().map(render_case).collect::<Vec<_>>().join("\n") + "\n" + &table(&reports);
    out.write("summary.json", json.as_bytes())?;
    out.write("table.txt", text.as_bytes())?;
    // A diverged case has no record: no time series and no pictures of it (its status is in the
    // summary and the table).
    let valid: Vec<(CaseReport, SteadyRun)> = runs.into_iter().filter(|(c, _)| c.status != RunStatus::Diverged).collect();
    for (c, r) in &valid {
        out.write(&format!("timeseries_psi{:03.0}.csv", c.psi_deg.unwrap_or(0.0)), timeseries_csv(base, r).as_bytes())?;
    }
    if with_plots && !valid.is_empty() {
        plots(out.path(), base, &valid).map_err(|e| out.named(e))?;
    }
    Ok(Written { reports, text })
}
