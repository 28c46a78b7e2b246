//! Sweeps: the sweep file ([`spec`]) with a grid or a sampled design ([`sampled`], drawn by the
//! counter-based designs of [`sample`]), running its points as reduced-model ensembles on the GPU
//! or CPU backend ([`run`]), the records and manifests they make ([`dataset`]), streamed to
//! sharded, resumable files ([`output`]) and joined by [`merge`].

pub mod dataset;
pub mod job;
pub mod merge;
pub mod output;
pub mod run;
pub mod sample;
pub mod sampled;
pub mod spec;

pub use spec::{CrackParams, Params, Sweep, SweepSpec};
