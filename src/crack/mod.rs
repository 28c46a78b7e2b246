//! Breathing transverse surface crack (reference `crack-mechanics.md`).
//!
//! - [`tada`]: geometry functions F1, F2, F_II, F_III of the edge-cracked strip;
//! - [`flexibility`]: strip SIFs per unit generalized force and the 6×6 local flexibility of an
//!   arbitrary open part of the crack (Papadopoulos–Dimarogonas, Castigliano, the g gᵀ form);
//! - [`closure`]: the crack closure line from the internal forces (sign of the mode-I SIF along
//!   the crack front);
//! - [`table`]: closure-line tables (cumulative strip integrals) per depth and across depths;
//! - [`element`]: the cracked 12×12 shaft element in the fixed frame.
//!
//! Crack frame (rotating with the shaft): ξ along the crack edge, η from the shaft centre toward
//! the crack mouth, z = shaft axis (our x). Generalized forces at the crack section in the order
//! Q = [F_ξ, F_η, F_z, M_ξ, M_η, M_z]; positive M_ξ puts the cracked side in tension (opens it).

pub mod breathing;
pub mod closure;
pub mod element;
pub mod flexibility;
pub mod table;
pub mod tada;

pub use flexibility::{CrackConstants, CrackSection};
