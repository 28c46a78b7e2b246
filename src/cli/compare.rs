//! `rotorsweep compare`: the same case on the full order and on the reduced model, and the
//! deviation of every channel and harmonic (the reduced model's acceptance criterion on 0X–4X,
//! [`rotorsweep::compare::allowance`]). The arguments and their conversion; the comparison is the library's
//! ([`rotorsweep::compare`]).

use super::simulate::{ReducedArgs, RunArgs};
use super::{emit, load_model};
use clap::Args;
use rotorsweep::compare::{render_comparison, Comparison};
use rotorsweep::error::Result;
use rotorsweep::report::{check_node, configure};
use std::path::PathBuf;

/// Arguments of `rotorsweep compare` (those of `simulate`, less `--reduced` and `--orbit`).
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Model file (JSON); default: the embedded seed-paper rig.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Angle ψ of CR2 from CR1 [deg], positive in the direction of rotation.
    #[arg(long, allow_hyphen_values = true)]
    pub psi: Option<f64>,
    /// Crack depths A1,A2,... [m], one per crack of the model, comma-separated.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = super::simulate::parse_f64_trimmed)]
    pub depths: Option<Vec<f64>>,
    /// Node for the node harmonics (default: the last disc, D2).
    #[arg(long)]
    pub node: Option<usize>,
    /// Run options (both models).
    #[command(flatten)]
    pub run: RunArgs,
    /// Reduced-model options.
    #[command(flatten)]
    pub model_reduction: ReducedArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `rotorsweep compare`.
pub fn run(a: &CompareArgs) -> Result<()> {
    let base = load_model(&a.model)?;
    let rotor = configure(&base, a.psi, a.depths.as_deref())?;
    let opt = a.run.options(base.n_dof())?;
    let node = a.node.unwrap_or_else(|| rotor.response_point().1);
    check_node(&rotor, node)?;
    // Every refusal before the full order's seconds of work: the reduced options (ranges) here,
    // then the reduced basis and its run settings ([`Comparison::run`]).
    let ro = a.model_reduction.options(&opt, node, a.run.periodic_starts)?;
    let c = Comparison::run(&rotor, &opt, node, &ro)?;
    emit(a.json, &c, render_comparison)?;
    c.flag()
}
