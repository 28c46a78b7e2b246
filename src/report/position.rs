//! What a run reports per position, in the JSON `simulate --json` and the sweep records write:
//! displacement harmonics (and, at AMB positions, the control current), SI units. The types
//! read back as they are written (`Deserialize`: `identify` reads a `simulate --json` document,
//! [`super::CaseReport`]).

use crate::model::Rotor;
use crate::reduced::ReducedRun;
use crate::sim::steady::RunStatus;
use crate::spectrum::Harmonic;
use serde::{Deserialize, Serialize};

/// Control-current harmonics of an AMB [A]: the PD law's commanded current i_c.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControlCurrent {
    /// Horizontal (y) channel.
    pub horizontal: Vec<Harmonic>,
    /// Vertical (z) channel.
    pub vertical: Vec<Harmonic>,
}

/// Harmonics of one position.
///
/// Read back, the name and the node may be absent (a document cut down to the harmonics, as
/// `identify` needs them): they then read as `""` and 0.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PositionHarmonics {
    /// Position name (disc, bearing or `node N`).
    #[serde(default)]
    pub name: String,
    /// Node (0-based).
    #[serde(default)]
    pub node: usize,
    /// Horizontal (y) displacement harmonics [m].
    pub horizontal: Vec<Harmonic>,
    /// Vertical (z) displacement harmonics [m].
    pub vertical: Vec<Harmonic>,
    /// Axial displacement harmonics [m] (node only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axial: Option<Vec<Harmonic>>,
    /// Torsion angle harmonics [rad] (node only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torsional: Option<Vec<Harmonic>>,
    /// Control-current harmonics [A] (AMB positions, both models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control_current: Option<ControlCurrent>,
    /// The last recorded revolution of the orbit from shaft angle 0, when asked for (`--orbit`;
    /// the full order gives every step, the reduced model 64 samples at shaft angles 2π j/64).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orbit: Option<Orbit>,
}

/// Orbit samples over one revolution, first sample at shaft angle 0 [m].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Orbit {
    /// Horizontal displacement y [m].
    pub y: Vec<f64>,
    /// Vertical displacement z [m].
    pub z: Vec<f64>,
}

/// Decimated orbits added to the positions of a reduced run (as [`reduced_positions`] orders
/// them): `orbits[ch]` holds the samples of displacement channel `ch` (node y, z, axial, torsion,
/// then each AMB's y, z; a reduced run keeps [`crate::reduced::kernel::ORBIT_POINTS`] per
/// revolution from shaft angle 0). Positions whose channels have no samples get none.
pub fn add_reduced_orbits(positions: &mut [PositionHarmonics], orbits: &[Vec<f64>]) {
    for (i, p) in positions.iter_mut().enumerate() {
        let (y, z) = lateral_channels(i);
        if let (Some(oy), Some(oz)) = (orbits.get(y), orbits.get(z)) {
            if !oy.is_empty() {
                p.orbit = Some(Orbit { y: oy.clone(), z: oz.clone() });
            }
        }
    }
}

/// The horizontal and vertical displacement channels of position `i` of [`reduced_positions`]:
/// the node (channels 0, 1), then AMB a = i − 1 (channels 4 + 2a, 5 + 2a).
fn lateral_channels(i: usize) -> (usize, usize) {
    if i == 0 {
        (0, 1)
    } else {
        (2 + 2 * i, 3 + 2 * i)
    }
}

/// The positions of a reduced run as the full order reports them (node, then each AMB with its
/// control current); empty when the run diverged.
pub fn reduced_positions(rotor: &Rotor, node: usize, run: &ReducedRun) -> Vec<PositionHarmonics> {
    let mut positions = Vec::new();
    if run.status() == RunStatus::Diverged {
        return positions;
    }
    let d = |k: usize| run.displacement[k].harmonics.clone();
    let (y, z) = lateral_channels(0);
    positions.push(PositionHarmonics {
        name: rotor.node_name(node),
        node,
        horizontal: d(y),
        vertical: d(z),
        axial: Some(d(2)),
        torsional: Some(d(3)),
        control_current: None,
        orbit: None,
    });
    for (a, spec) in rotor.spec.ambs.iter().enumerate() {
        let (y, z) = lateral_channels(1 + a);
        positions.push(PositionHarmonics {
            name: spec.name.clone(),
            node: spec.node,
            horizontal: d(y),
            vertical: d(z),
            axial: None,
            torsional: None,
            control_current: Some(ControlCurrent {
                horizontal: run.current[2 * a].harmonics.clone(),
                vertical: run.current[2 * a + 1].harmonics.clone(),
            }),
            orbit: None,
        });
    }
    positions
}

/// ψ [deg] in [0, 360) of a rotor with two cracks or more.
pub fn psi_of(rotor: &Rotor) -> Option<f64> {
    (rotor.spec.cracks.len() >= 2).then(|| crate::model::psi::psi_deg_between(rotor.spec.cracks[0].angle, rotor.spec.cracks[1].angle))
}
