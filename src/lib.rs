//! # rotorsweep
//!
//! Rotors with breathing transverse cracks on active magnetic bearings (AMBs): the finite-element
//! model of the seed paper (Ferfecki et al., "Numerical simulations of steady-state of two-crack
//! rotor system supported by radial active magnetic bearings"), its modal analysis, and (in later
//! stages) the full-order f64 reference simulation, the reduced model and its WGSL ensembles.
//!
//! Layout:
//! - [`model`]: the model description (JSON, SI units), its validation, Euler–Bernoulli shaft
//!   elements, discs, supports, AMB force law, global assembly and static equilibrium.
//! - [`modal`]: undamped and damped (gyroscopic, AMB-linearized) eigenanalysis, Campbell table and
//!   critical speeds.
//! - [`gpu`]: the wgpu context and the adapter policy (`ROTORSWEEP_GPU`).
//! - [`cli`]: the subcommands behind the thin `rotorsweep` binary.
//!
//! Axes: x along the shaft from the coupling end, y horizontal, z vertical (up). The shaft spins
//! at `+ω` about `+x` (from `+y` toward `+z`). Every quantity is in SI units.

pub mod cli;
pub mod crack;
pub mod error;
pub mod gpu;
pub mod modal;
pub mod model;
pub mod plot;
pub mod quadrature;
pub mod sim;
pub mod spectrum;

pub use error::{Error, Result};
