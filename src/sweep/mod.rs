//! Sweeps: the design and its running. The sweep file ([`spec`], `sweeps/README.md`) with a
//! [`grid`] or a sampled design ([`sample_spec`], drawn by [`crate::draws`]), one [`point`] at a
//! time, with targets and splits ([`labels`]), run as reduced-model ensembles on the GPU or CPU
//! backend ([`run`]) into [`record`]s; [`crate::dataset`] writes them.

pub mod grid;
pub mod labels;
pub mod point;
pub mod record;
pub mod run;
pub mod sample_spec;
pub mod spec;

pub use point::{CrackParams, Params};
pub use spec::{Sweep, SweepSpec};
