//! `rotorsweep paper`: the seed paper's study on the default rig (ψ = 0°, 90°, 180°, 270°;
//! [`rotorsweep::paper`]). The arguments, and their conversion: the output folder is checked before
//! computing (never a symbolic link, never a folder holding the `--model` file) and written
//! through [`rotorsweep::staged_dir::StagedDir`]: complete or not at all, its errors naming `--out`. A
//! flagged case (diverged, touchdown, not steady) is written with its status and makes the exit
//! code 3.

use super::simulate::RunArgs;
use clap::Args;
use rotorsweep::error::Result;
use rotorsweep::paper;
use rotorsweep::report::CaseReport;
use rotorsweep::staged_dir::StagedDir;
use std::path::{Path, PathBuf};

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

/// `rotorsweep paper`.
pub fn run(a: &PaperArgs) -> Result<()> {
    let base = super::load_model(&a.model)?;
    let opt = a.run.options(base.n_dof())?;
    let rotors = paper::rotors(&base)?;
    // The target is checked against what it would replace and against the model (never deleted,
    // even with --force), and the staging folder made, before the minutes of computation.
    let inputs: Vec<(&str, &Path)> = a.model.iter().map(|m| ("--model", m.as_path())).collect();
    let out = StagedDir::prepare("--out", &a.out, a.force, &inputs)?;
    let runs = paper::run_cases(&rotors, &opt)?;
    // On any error the staging folder is removed (its drop) and the old target stays as it was.
    let written = paper::write(&out, &base, runs, !a.no_plots)?;
    out.commit()?;
    super::print_stdout(&format!("{}\nwrote {}\n", written.text, a.out.display()))?;
    written.reports.iter().try_for_each(CaseReport::flag)
}
