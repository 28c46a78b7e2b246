//! # rotorsweep
//!
//! Rotors with breathing transverse cracks on active magnetic bearings (AMBs): the finite-element
//! model of the seed paper (Ferfecki et al., "Numerical simulations of steady-state of two-crack
//! rotor system supported by radial active magnetic bearings"), its modal analysis, crack
//! mechanics, the full-order f64 reference simulation, the reduced (modal) model as a WGSL
//! compute kernel with its bit-exact f32/f64 CPU mirror, sweeps run as ensembles into datasets,
//! and `identify`, the inverse problem. `docs/README.md` is the map.
//!
//! Layout, by floor (each imports only from the floors below it):
//! - the model and its mechanics: [`model`] (the model file, JSON in SI units, its validation,
//!   shaft elements, discs, supports, the AMB force law, the assembly and statics), [`crack`]
//!   (Tada functions, Papadopoulos–Dimarogonas flexibility, closure line, tables, the cracked
//!   element), [`modal`] (eigenanalysis, Campbell table, critical speeds, `modes`' report).
//! - the simulations: [`sim`] (the full-order f64 reference: banded HHT-α, nonlinear AMBs, the
//!   breathing-crack loop, steady state), [`reduced`] (modes + residual flexibility, the cracks
//!   as massless opening coordinates, the RK4 kernel's CPU mirror, generic over f32/f64),
//!   [`gpu`] (the wgpu context, the adapter policy `ROTORSWEEP_GPU`, the WGSL ensembles).
//! - the common ground floor of the sweep and `identify`: [`engine`] (CPU or GPU), [`channels`]
//!   (the measured channels, their kinds and units), [`sensor`] (the sensor model), [`draws`]
//!   (counter-based random draws, Sobol', LHS), [`atomic`] (atomic writes), [`staged_dir`] (an
//!   output folder written complete or not at all), [`fault`] (crash injection for the writers'
//!   tests), [`report`] (what a run reports: harmonics per position, the `simulate --json`
//!   document of one case, written and read back, and its making from a run), [`spectrum`],
//!   [`plot`], [`quadrature`], [`stdio`] (diagnostics that never panic, a closed standard output
//!   an error), [`error`].
//! - the sweep and the inverse problem, side by side: [`sweep`] (the design: the sweep file, its
//!   points, grid or sampled, labels, running them as ensembles) with [`dataset`] (writing them
//!   safely: records, columns, manifests, journals, shards, Parquet, merge), and [`identify`]
//!   (cracks and unbalance from measured AMB harmonics).
//! - the studies: [`compare`] (the reduced model against the full order on one case: deviations
//!   and the acceptance criterion of `compare` and `validate`), [`paper`] (the seed paper's study,
//!   ψ = 0°, 90°, 180°, 270°: cases, table, CSV, pictures).
//!
//! The `rotorsweep` binary (`src/main.rs`) parses the command line in its private `cli` module
//! (the only place clap is used) and calls this library.
//!
//! Axes: x along the shaft from the coupling end, y horizontal, z vertical (up). The shaft spins
//! at `+ω` about `+x` (from `+y` toward `+z`). Every quantity is in SI units.

pub mod atomic;
pub mod channels;
pub mod compare;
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
pub mod paper;
pub mod plot;
pub mod quadrature;
pub mod reduced;
pub mod report;
pub mod sensor;
pub mod sim;
pub mod spectrum;
pub mod staged_dir;
pub mod stdio;
pub mod sweep;

pub use error::{Error, Result};
