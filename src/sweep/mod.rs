//! Sweeps: the sweep file ([`spec`]), running its points as reduced-model ensembles on the GPU or
//! CPU backend ([`run`]), and the dataset they make (a header and one record per point,
//! [`dataset`]).

pub mod dataset;
pub mod run;
pub mod spec;

pub use spec::{Params, Sweep, SweepSpec};
