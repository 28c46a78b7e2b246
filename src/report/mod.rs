//! What a run reports, in the documents the commands write: per position, the harmonics
//! ([`PositionHarmonics`], `position.rs`); per case, the `simulate --json` document
//! ([`CaseReport`], `case.rs`), which `identify` reads back as a measurement; and the making of
//! a case's report from a run ([`run_case`], [`run_reduced_case`], `summarize.rs`).

mod case;
mod position;
mod summarize;

pub use self::case::{render_case, CaseReport, ReducedInfo, MAX_ORDER, PHASE_ORIGIN};
pub use self::position::{add_reduced_orbits, psi_of, reduced_positions, ControlCurrent, Orbit, PositionHarmonics};
pub use self::summarize::{check_node, configure, positions, reduced_report, run_case, run_reduced_case, run_reduced_case_on};
