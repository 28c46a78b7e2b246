//! One point's result as the run makes it ([`Record`]): its status, the harmonics at each position
//! as `simulate --json` writes them, and every channel's features (measured, and clean beside
//! them where asked) that [`crate::dataset`] writes as a record line.

use super::point::Params;
use crate::report::PositionHarmonics;
use crate::sim::steady::RunStatus;
use serde::Serialize;

/// Harmonic orders in a record (0X…8X).
pub const ORDERS: usize = crate::reduced::kernel::HARMONICS;

/// One channel's features in a flat record.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelFeatures {
    /// Amplitudes A_0…A_8 (A_0 is the mean: the static offset).
    pub amp: [f64; ORDERS],
    /// Phases φ_0…φ_8 [rad] of A_k cos(kΩt + φ_k).
    pub phase: [f64; ORDERS],
    /// Peak-to-peak value over the last recorded revolution.
    pub ptp: f64,
    /// Decimated orbit (`run.orbit_points` samples from shaft angle 0) of a lateral channel;
    /// empty for the others or when no orbits are asked for.
    pub orbit: Vec<f64>,
}

/// One point's result.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// Point index in the sweep (row-major over its axes, ψ fastest).
    pub id: usize,
    /// The point's parameters (every parameter, swept or not).
    pub params: Params,
    /// `ok`, `not_steady`, `touchdown` or `diverged` (then `positions` is empty).
    pub status: RunStatus,
    /// Revolutions integrated before the record.
    pub revs_to_steady: usize,
    /// Why a diverged run stopped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// AMBs whose journal reached the backup clearance.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub touchdown_bearings: Vec<String>,
    /// Harmonics at the node and at each AMB, exactly as `simulate --json` writes them.
    pub positions: Vec<PositionHarmonics>,
    /// The flat features of every channel ([`channel_columns`] order; empty when diverged): what
    /// the sensors report when the sweep has a sensor model, else the clean values (a channel
    /// whose values are clean is written under its `clean_` name:
    /// `crate::dataset::columns::written_channels`).
    #[serde(skip)]
    pub channels: Vec<ChannelFeatures>,
    /// The clean simulator values beside measured ones (`sensors.clean_columns`; else empty).
    #[serde(skip)]
    pub clean: Vec<ChannelFeatures>,
    /// Touchdown flag of each AMB (model order).
    #[serde(skip)]
    pub touchdown: Vec<bool>,
}
