//! # rotorsweep
//!
//! Rotors with breathing transverse cracks on active magnetic bearings (AMBs): the finite-element
//! model of the seed paper (Ferfecki et al., "Numerical simulations of steady-state of two-crack
//! rotor system supported by radial active magnetic bearings"), its modal analysis, crack mechanics and the
//! full-order f64 reference simulation and the reduced (modal) model with its f32/f64 kernel mirror;
//! the WGSL ensembles come next.
//!
//! Layout (imports flow one way: model → crack → sim → … → cli):
//! - [`model`]: the model description (JSON, SI units), its validation, Euler–Bernoulli shaft
//!   elements, discs, supports, AMB force law, global assembly (the one definition of the linear
//!   damping and stiffness) and static equilibrium.
//! - [`modal`]: undamped and damped (gyroscopic, AMB-linearized) eigenanalysis, Campbell table,
//!   critical speeds and the modal report of the `modes` command.
//! - [`crack`]: crack mechanics (Tada functions, Papadopoulos–Dimarogonas flexibility, closure
//!   line, closure-line tables, the cracked element); it reads the model, never the reverse.
//! - [`sim`]: the full-order f64 reference simulation (banded HHT-α with nonlinear AMBs and the
//!   breathing-crack loop), steady state, frequency-domain unbalance response.
//! - [`reduced`]: the reduced model: modes + residual flexibility, the cracks as massless opening
//!   coordinates, the RK4 step written as the WGSL kernel will be (generic over f32/f64).
//! - [`spectrum`]: harmonic amplitudes and phases of periodic records.
//! - [`plot`]: PNG/SVG pictures (orbits, spectra, time histories).
//! - [`quadrature`]: Gauss–Legendre rules.
//! - [`gpu`]: the wgpu context and the adapter policy (`ROTORSWEEP_GPU`).
//! - [`identify`]: the inverse problem: cracks and unbalance from measured AMB harmonics.
//! - [`stdio`]: the standard streams handled as data: diagnostics that never panic, a closed
//!   or failing standard output an error.
//! - [`cli`]: the subcommands behind the thin `rotorsweep` binary (the only place clap is used).
//!
//! Axes: x along the shaft from the coupling end, y horizontal, z vertical (up). The shaft spins
//! at `+ω` about `+x` (from `+y` toward `+z`). Every quantity is in SI units.

pub mod atomic;
pub mod channels;
pub mod cli;
pub mod crack;
pub mod dataset;
pub mod draws;
pub mod engine;
pub mod error;
pub mod fault;
pub mod gpu;
pub mod identify;
pub mod modal;
pub mod model;
pub mod plot;
pub mod quadrature;
pub mod reduced;
pub mod report;
pub mod sensor;
pub mod sim;
pub mod spectrum;
pub mod stdio;
pub mod sweep;

pub use error::{Error, Result};
