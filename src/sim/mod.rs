//! The full-order f64 reference simulation: banded linear algebra ([`banded`]), the breathing
//! cracks of a run ([`crack`]), HHT-α time integration with the nonlinear AMBs and the crack
//! algebraic loop ([`integrator`]), the slow modes' periodic orbit ([`restart`]), and steady-state
//! detection and recording ([`steady`]).

pub mod banded;
pub mod crack;
pub mod harmonic;
pub mod integrator;
pub mod restart;
pub mod steady;
