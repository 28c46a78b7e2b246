//! `rotorsweep identify`: cracks and unbalance from measured AMB harmonics (`docs/IDENTIFY.md`).
//! Every input is read and checked, and every output target checked, before a trajectory runs.

use super::sweep_run::{engine, BackendArg};
use super::PrecisionArg;
use clap::Args;
use rotorsweep::dataset::destination::{classify, open_stream, refuse_inputs, Target};
use rotorsweep::error::{Error, Result};
use rotorsweep::identify::measured::{self, Noise};
use rotorsweep::identify::report::{render, report};
use rotorsweep::identify::{search, Forward, Options, Prior, PriorSpec};
use rotorsweep::reduced::Precision;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `rotorsweep identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// What was measured: the measured format (`rotorsweep-measured/1`), a `simulate --json`
    /// document, or dataset records of `rotorsweep run` (JSON Lines); repeat the flag to fit
    /// several files together (several speeds).
    #[arg(long, required = true)]
    pub measured: Vec<PathBuf>,
    /// Model file (JSON); default: the embedded seed-paper rig. Its cracks are ignored (each
    /// candidate has its own).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// What to search (JSON: cracks, elements, position, a_over_d, eccentricity_max_m, p_scale,
    /// d_scale: a number fixes an AMB gain scale, [lo, hi] fits it); default: 0, 1 or 2 cracks
    /// anywhere on the shaft, a/D 0.05…0.4, the nominal gains.
    #[arg(long)]
    pub prior: Option<PathBuf>,
    /// Where the ensembles run (auto: the CPU backend).
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// Kernel precision (f64: finite-difference Jacobians need it on small harmonics).
    #[arg(long, value_enum, default_value_t = PrecisionArg::F64)]
    pub precision: PrecisionArg,
    /// Global candidates over all crack counts (8…100000; one crack : two cracks = 1 : 2).
    #[arg(long, default_value_t = 384)]
    pub budget: i64,
    /// Seed of the global stage's scrambled Sobol' design.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Distinct element sets refined per crack count (1…16).
    #[arg(long, default_value_t = 3)]
    pub starts: i64,
    /// Levenberg–Marquardt iterations per refinement (1…100).
    #[arg(long, default_value_t = 12)]
    pub max_iter: i64,
    /// Channels fitted: `amb` (AMB probes and coil currents: what a machine has), `all` (with the
    /// node channels; those without noise levels, or held by dataset records only as clean
    /// values, left out and named, as `node_torsion`), or a comma-separated list of columns
    /// (amb0_y, amb1_current_z, node_y, …).
    #[arg(long, default_value = "amb")]
    pub channels: String,
    /// Noise of inputs that carry none: `sensors` (the datasets' default sensor model) or
    /// `fraction:F` (F of each channel's 1X; it also overrides a measured file's noise_std).
    #[arg(long, value_parser = Noise::parse)]
    pub noise: Option<Noise>,
    /// Draw the noise into the measured values with this seed (synthetic measurements from clean
    /// simulator output).
    #[arg(long)]
    pub add_noise: Option<u64>,
    /// Samples per record of dataset inputs, for `--noise sensors` (steps per revolution ×
    /// recorded revolutions of the sweep; 16…2^24).
    #[arg(long, default_value_t = 2048)]
    pub record_samples: i64,
    /// Standard deviation of every fitted channel's sensor gain error, as the fit assumes it
    /// (0…0.5; each channel's gain is fitted against it, 0: gains known); default: the default
    /// sensors' (0.02 for a probe, 0.005 for a current sensor) with `--noise sensors`, a measured
    /// file's `gain_std`, else 0. `--add-noise` draws the gain errors of `--noise`'s sensors.
    #[arg(long)]
    pub gain_std: Option<f64>,
    /// How the sensors' gain errors relate across several `--measured` records (speeds):
    /// `per-record` (each record's own, as dataset records draw them) or `shared` (one per
    /// channel: one rig's sensors, not recalibrated between the speeds; `--add-noise` then
    /// draws one gain error per channel too).
    #[arg(long, value_enum, default_value_t = GainsArg::PerRecord)]
    pub gains: GainsArg,
    /// Configurations to test besides the search (JSON list of `{"cracks": [{"element": E,
    /// "a_over_d": A, "angle_deg": G}, ...]}`): each refined in depth, angle and unbalance with its
    /// elements kept, and reported with its χ² and BIC.
    #[arg(long)]
    pub hypotheses: Option<PathBuf>,
    /// Run the half turns and element scans in every crack class. By default a class of two
    /// cracks skips them where its refined starts fit less than half a crack's BIC penalty
    /// (3 ln n / 2) better than one crack: it could then win only if they gained more than that.
    #[arg(long)]
    pub exhaustive: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Also write the JSON report to this file (atomically), a FIFO or a device; `-`: standard
    /// output, the JSON in place of the text (as `--json`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the picture of measured against fitted harmonics to BASE.png and BASE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Invocations per workgroup on the GPU.
    #[arg(long, default_value_t = rotorsweep::gpu::shader::DEFAULT_WORKGROUP)]
    pub workgroup: u32,
}

/// `--gains`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GainsArg {
    /// One gain error per record and channel.
    PerRecord,
    /// One gain error per channel, shared by the records.
    Shared,
}

/// Read the input file `p` given by `flag`; a file that cannot be read is that flag's error.
fn read_input(flag: &str, p: &std::path::Path) -> Result<String> {
    rotorsweep::model::read_bounded(p).map_err(|e| match e {
        Error::Io { cause, .. } => Error::invalid(flag, p.display(), format!("cannot be read: {cause}")),
        e => e,
    })
}

fn range(flag: &str, v: i64, lo: i64, hi: i64) -> Result<usize> {
    if (lo..=hi).contains(&v) {
        Ok(v as usize)
    } else {
        Err(Error::invalid(flag, v, format!("must be in {lo}..={hi}")))
    }
}

/// Which columns a filter keeps.
type Filter = Box<dyn Fn(&str) -> bool>;

/// The channel filter of `--channels`.
fn channel_filter(spec: &str, n_ambs: usize) -> Result<Filter> {
    let all = rotorsweep::channels::channel_columns(n_ambs);
    match spec {
        "amb" => Ok(Box::new(|c: &str| c.starts_with("amb"))),
        "all" => Ok(Box::new(|_: &str| true)),
        list => {
            let names: Vec<String> = list.split(',').map(|s| s.trim().to_string()).collect();
            for n in &names {
                if !all.contains(n) {
                    return Err(Error::invalid(
                        "--channels",
                        format!("{list:?}"),
                        format!("{n:?} is no column: give amb or all alone, or a comma-separated list of columns among {}", all.join(", ")),
                    ));
                }
            }
            Ok(Box::new(move |c: &str| names.iter().any(|n| n == c)))
        }
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct HypothesisCrack {
    element: usize,
    a_over_d: f64,
    angle_deg: f64,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Hypothesis {
    cracks: Vec<HypothesisCrack>,
}

/// Parse and check `--hypotheses` (elements on the shaft, distinct, at most two cracks; a/D
/// within the prior's range).
fn hypotheses(text: &str, what: &str, rotor: &rotorsweep::model::Rotor, prior: &Prior) -> Result<Vec<rotorsweep::identify::Candidate>> {
    let list: Vec<Hypothesis> = rotorsweep::model::parse_json(text, what)?;
    let n = rotor.n_elements();
    let mut out = Vec::new();
    for (i, h) in list.iter().enumerate() {
        let at = |f: &str| format!("{what}: [{i}].{f}");
        if h.cracks.len() > 2 {
            return Err(Error::invalid(at("cracks"), h.cracks.len(), "at most 2 cracks"));
        }
        let mut cracks = Vec::new();
        for (k, c) in h.cracks.iter().enumerate() {
            if !(1..=n).contains(&c.element) || h.cracks[..k].iter().any(|o| o.element == c.element) {
                return Err(Error::invalid(
                    at(&format!("cracks[{k}].element")),
                    c.element,
                    format!("must be a distinct element in 1..={n}"),
                ));
            }
            if !(c.a_over_d >= prior.a_over_d[0] && c.a_over_d <= prior.a_over_d[1]) {
                return Err(Error::invalid(
                    at(&format!("cracks[{k}].a_over_d")),
                    c.a_over_d,
                    format!("must be within the prior's a/D range {:?}", prior.a_over_d),
                ));
            }
            if !c.angle_deg.is_finite() {
                return Err(Error::invalid(at(&format!("cracks[{k}].angle_deg")), c.angle_deg, "must be finite"));
            }
            cracks.push(rotorsweep::identify::CrackGuess {
                element: c.element,
                a_over_d: c.a_over_d,
                angle: rotorsweep::identify::fit::wrap(c.angle_deg.to_radians()),
            });
        }
        cracks.sort_by_key(|g| g.element);
        out.push(rotorsweep::identify::Candidate::new(cracks, vec![num_complex::Complex64::new(0.0, 0.0); rotor.spec.discs.len()], prior));
    }
    Ok(out)
}

/// `rotorsweep identify`.
pub fn run(a: &IdentifyArgs) -> Result<()> {
    let t0 = Instant::now();
    let budget = range("--budget", a.budget, 8, 100_000)?;
    let starts = range("--starts", a.starts, 1, 16)?;
    let max_iter = range("--max-iter", a.max_iter, 1, 100)?;
    let samples = range("--record-samples", a.record_samples, 16, 1 << 24)?;
    range("--workgroup", a.workgroup.into(), 1, 1024)?;
    if let Some(g) = a.gain_std {
        measured::check_gain_std("--gain-std", g)?;
    }
    let rotor = super::load_model(&a.model)?;
    // A measurement given twice would count twice; clean values given twice with `--add-noise`
    // are two records, each drawn its own noise (a rig recorded twice).
    for (i, p) in a.measured.iter().enumerate() {
        match a.measured[..i].iter().find(|q| rotorsweep::dataset::destination::same_file(p, q)) {
            Some(q) if a.add_noise.is_none() => {
                return Err(Error::invalid(
                    "--measured",
                    p.display(),
                    format!(
                        "is {} again: its data would count twice (with --add-noise each copy is a record of its own draw)",
                        q.display()
                    ),
                ))
            }
            _ => {}
        }
    }
    let prior_spec: PriorSpec = match &a.prior {
        Some(p) => rotorsweep::model::parse_json(&read_input("--prior", p)?, &p.display().to_string())?,
        None => PriorSpec::default(),
    };
    let prior = Prior::new(&prior_spec, &rotor)?;
    let hypotheses = match &a.hypotheses {
        Some(p) => hypotheses(&read_input("--hypotheses", p)?, &p.display().to_string(), &rotor, &prior)?,
        None => Vec::new(),
    };
    let mut m: Option<measured::Measured> = None;
    for path in &a.measured {
        let what = path.display().to_string();
        let one = measured::parse(&read_input("--measured", path)?, &what, a.noise, samples)?;
        one.require_amb_channels(rotor.spec.ambs.len(), "--measured", &what)?;
        match &mut m {
            None => m = Some(one),
            Some(all) => all.join(one),
        }
    }
    let mut m = m.expect("clap requires --measured");
    // `all`: every channel with noise levels; the others are named in the report.
    m.select(&*channel_filter(&a.channels, rotor.spec.ambs.len())?, "--channels", a.channels == "all")?;
    // Inputs never become outputs; targets checked before any run.
    let mut inputs = a.measured.clone();
    inputs.extend(a.model.clone());
    inputs.extend(a.prior.clone());
    inputs.extend(a.hypotheses.clone());
    let target = classify("--out", a.out.as_deref())?;
    if let Target::File(p) | Target::Stream(p) = &target {
        refuse_inputs("--out", p, std::slice::from_ref(p), &inputs)?;
    }
    if let Some(base) = &a.plot {
        let pics = [base.with_extension("png"), base.with_extension("svg")];
        for p in &pics {
            if let Target::Stream(_) = classify("--plot", Some(p))? {
                return Err(Error::invalid("--plot", p.display(), "must name regular files (BASE.png, BASE.svg)"));
            }
        }
        refuse_inputs("--plot", base, &pics, &inputs)?;
        if let Target::File(o) | Target::Stream(o) = &target {
            if let Some(p) = pics.iter().find(|p| *p == o || rotorsweep::dataset::destination::same_file(p, o)) {
                return Err(Error::invalid(
                    "--plot",
                    base.display(),
                    format!("would write {}, the --out file: give another BASE", p.display()),
                ));
            }
        }
    }
    // What the fit assumes of the gains; `--add-noise` drew those of `--noise`'s sensors
    // (shared or not as `--gains` says). Shared gains need one prior per channel: the files'
    // unless `--gain-std` sets one for all.
    if a.gains == GainsArg::Shared {
        match a.gain_std {
            None => m.share_gains("--gains")?,
            Some(_) => m.gains = measured::Gains::Shared,
        }
    }
    if let Some(seed) = a.add_noise {
        m.add_noise(seed);
    }
    if let Some(g) = a.gain_std {
        m.set_gain_std(g);
    }
    let precision = match a.precision {
        PrecisionArg::F32 => Precision::F32,
        PrecisionArg::F64 => Precision::F64,
    };
    let eng = engine(a.backend, a.workgroup)?;
    let fw = Forward::new(&rotor, &prior, &m, &eng, precision)?;
    let opts = Options { budget, seed: a.seed, starts, max_iter, hypotheses, exhaustive: a.exhaustive };
    let s = search(&fw, &m, &prior, rotor.spec.discs.len(), &opts)?;
    let r = report(&fw, &m, &prior, &rotor, &s, &eng.describe(), precision.as_str(), t0.elapsed().as_secs_f64());
    let text = serde_json::to_string_pretty(&r).map_err(|e| Error::Numerical(format!("cannot write JSON: {e}")))? + "\n";
    if let Some(base) = &a.plot {
        let panels: Vec<rotorsweep::plot::FitPanel> = r
            .fit
            .iter()
            .map(|f| rotorsweep::plot::FitPanel {
                label: format!("{} at {} rad/s [{}]", f.column, f.speed_rad_s, rotorsweep::channels::channel_unit(&f.column)),
                measured: f.measured_amp.clone(),
                fitted: f.fitted_amp.clone(),
                sigma: f.sigma.clone(),
            })
            .collect();
        let title = if r.healthy { "identify: healthy".to_string() } else { format!("identify: {} crack(s)", r.n_cracks) };
        rotorsweep::plot::harmonic_fit(base, &title, &panels)?;
    }
    match &target {
        Target::Stdout => {}
        Target::Stream(p) => {
            use std::io::Write;
            open_stream("--out", p)?.write_all(text.as_bytes()).map_err(Error::sink(p))?;
        }
        Target::File(p) => rotorsweep::atomic::write_atomic(p, &text)?,
    }
    // `--out -` is standard output: the JSON goes there, as with `--json`.
    if a.json || target == Target::Stdout && a.out.is_some() {
        super::print_stdout(&text)
    } else {
        super::print_stdout(&render(&r))
    }
}
