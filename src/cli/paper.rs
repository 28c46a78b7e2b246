//! `rotorsweep paper`: the seed paper's study on the default rig — steady state for ψ = 0°, 90°,
//! 180°, 270°, a summary JSON, a terminal table of the harmonic amplitudes, and pictures (orbits of
//! D2, spectra of horizontal, vertical, axial and torsional motion, axial and torsional time
//! histories) as PNG and SVG. Cases run in parallel on the available cores. The output folder is
//! checked before computing (never a symbolic link, never a folder holding the `--model` file)
//! and written through [`super::output::StagedDir`]: complete or not at all, its errors naming
//! `--out`. A flagged case (diverged, touchdown, not steady) is written with its status and makes the
//! exit code 3.

use super::output::StagedDir;
use super::simulate::{configure, render_case, run_case, CaseReport, RunArgs};
use crate::error::{Error, Result};
use crate::model::dof::{index, TX, UX, UY, UZ};
use crate::model::Rotor;
use crate::plot::{self, Series};
use crate::sim::steady::{RunStatus, SteadyRun};
use clap::Args;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The paper's angles between the cracks [deg].
pub const PAPER_PSI: [f64; 4] = [0.0, 90.0, 180.0, 270.0];

/// Arguments of `rotorsweep paper`.
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Output folder: created, or replaced as a whole with `--force` (a non-empty folder is
    /// refused without it; a symbolic link, or a folder holding the --model file, always).
    /// Written complete or not at all.
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    /// Replace a non-empty `--out` folder.
    #[arg(long)]
    pub force: bool,
    /// Model file (JSON); default: the embedded seed-paper rig.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Run options.
    #[command(flatten)]
    pub run: RunArgs,
    /// Skip the pictures (JSON and table only).
    #[arg(long)]
    pub no_plots: bool,
}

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
                let h = crate::spectrum::harmonics(&row(r, index(node, dof)), r.revs, super::simulate::MAX_ORDER);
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

/// `rotorsweep paper`.
pub fn run(a: &PaperArgs) -> Result<()> {
    let base = super::load_model(&a.model)?;
    let opt = a.run.options(base.n_dof())?;
    if base.spec.cracks.len() != 2 {
        return Err(Error::invalid(
            "cracks",
            format!("{} crack(s)", base.spec.cracks.len()),
            "the paper's study needs a model with exactly two cracks (CR2 is turned to psi = 0, 90, 180, 270 deg from CR1)",
        ));
    }
    let rotors: Vec<Rotor> = PAPER_PSI.iter().map(|&p| configure(&base, Some(p), None)).collect::<Result<_>>()?;
    // The target is checked against what it would replace and against the model (never deleted,
    // even with --force), and the staging folder made, before the minutes of computation.
    let inputs: Vec<(&str, &Path)> = a.model.iter().map(|m| ("--model", m.as_path())).collect();
    let out = StagedDir::prepare("--out", &a.out, a.force, &inputs)?;
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(rotors.len());
    let mut results: Vec<Option<Result<(CaseReport, SteadyRun)>>> = (0..rotors.len()).map(|_| None).collect();
    std::thread::scope(|s| {
        let chunks: Vec<Vec<usize>> = (0..threads).map(|t| (t..rotors.len()).step_by(threads).collect()).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|idx| {
                let (rotors, opt) = (&rotors, &opt);
                s.spawn(move || idx.into_iter().map(|i| (i, run_case(&rotors[i], opt, rotors[i].response_point().1))).collect::<Vec<_>>())
            })
            .collect();
        for h in handles {
            for (i, r) in h.join().expect("worker thread") {
                results[i] = Some(r);
            }
        }
    });
    let runs: Vec<(CaseReport, SteadyRun)> = results.into_iter().map(|r| r.expect("every case ran")).collect::<Result<_>>()?;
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
    // Every write error names `--out` and the user's path, not the hidden staging folder; on any
    // error the staging folder is removed (its drop) and the old target stays as it was.
    out.write("summary.json", json.as_bytes())?;
    out.write("table.txt", text.as_bytes())?;
    // A diverged case has no record: no time series and no pictures of it (its status is in the
    // summary and the table).
    let valid: Vec<(CaseReport, SteadyRun)> = runs.into_iter().filter(|(c, _)| c.status != RunStatus::Diverged).collect();
    for (c, r) in &valid {
        out.write(&format!("timeseries_psi{:03.0}.csv", c.psi_deg.unwrap_or(0.0)), timeseries_csv(&base, r).as_bytes())?;
    }
    if !a.no_plots && !valid.is_empty() {
        plots(out.path(), &base, &valid).map_err(|e| out.named(e))?;
    }
    out.commit()?;
    super::print_stdout(&format!("{text}\nwrote {}\n", a.out.display()))?;
    reports.iter().try_for_each(CaseReport::flag)
}
