//! `rotorsweep identify`: find the cracks from what the AMBs measure. The measured harmonics
//! ([`measured`]) are compared with the reduced model's ([`forward`], run as ensembles on the
//! CPU backend or a GPU adapter) by a noise-weighted least-squares misfit ([`fit`]); a global
//! Sobol' stage per crack count, a Levenberg–Marquardt stage with element scans ([`scan`], run
//! as depth families: [`family`]) and a BIC choice between 0, 1 and 2 cracks ([`search`]), every
//! run scored with the unbalance profiled out ([`profile`]), give ranked candidates with
//! Gauss–Newton uncertainties ([`report`]).
//! `docs/IDENTIFY.md` has the method, the noise model and the validation study on full-order
//! data.

pub mod family;
pub mod fit;
pub mod forward;
pub mod measured;
pub mod prior;
pub mod profile;
mod record;
pub mod report;
pub mod scan;
pub mod search;

pub use forward::{Candidate, CrackGuess, Forward};
pub use measured::{Measured, Noise};
pub use prior::{Prior, PriorSpec};
pub use search::{search, Options};
