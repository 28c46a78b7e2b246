//! The reduced (modal) rotor model with breathing cracks: modes of the uncracked rotor at its
//! operating point plus the residual flexibility ([`basis`]), the cracks as six massless opening
//! coordinates each and the exact AMB law as local forces, one RK4 step written loop for loop as
//! the WGSL kernel of `shaders/reduced/` is ([`kernel`], generic over f32/f64: its f32 instance is
//! the GPU kernel's bit-exact mirror), the host-side preparation of its flat buffers
//! ([`prepare`], with the slow modes' periodic restart: [`restart`]), the CPU ensembles
//! ([`ensemble`]) and the steady-state driver ([`run`]).
//! `docs/REDUCED.md` has the derivation and the validation against the full order.

pub mod basis;
pub mod check;
pub mod ensemble;
pub mod kernel;
pub mod prepare;
pub mod restart;
pub mod run;

pub use basis::{Basis, Truncation};
pub use run::{Precision, ReducedOptions, ReducedRun};
