//! The channels of a record: the node's and each AMB's measured quantities, their column names
//! (`node_y`, `amb0_current_z`, …), their kind (which sensor of a `sensors` section reads them),
//! SI unit and where on the rotor each is measured. Shared by the datasets and `identify`.

use crate::model::RotorSpec;

/// True for the channels that carry a decimated orbit: the lateral displacements (`node_y`,
/// `node_z`, `amb{a}_y`, `amb{a}_z`), not axial, torsion or control currents.
pub fn has_orbit(column: &str) -> bool {
    matches!(ChannelKind::of(column), ChannelKind::AmbProbe | ChannelKind::NodeProbe) && column != "node_axial"
}

/// Column prefixes of the channels of a flat record, in order: the node's `node_y`, `node_z`,
/// `node_axial`, `node_torsion`; each AMB a's `amb{a}_y`, `amb{a}_z` (sensor displacement), then
/// each AMB's `amb{a}_current_y`, `amb{a}_current_z` (control current), a 0-based as in the
/// model's `ambs`.
pub fn channel_columns(n_ambs: usize) -> Vec<String> {
    let mut c: Vec<String> = ["node_y", "node_z", "node_axial", "node_torsion"].iter().map(|s| s.to_string()).collect();
    for a in 0..n_ambs {
        c.push(format!("amb{a}_y"));
        c.push(format!("amb{a}_z"));
    }
    for a in 0..n_ambs {
        c.push(format!("amb{a}_current_y"));
        c.push(format!("amb{a}_current_z"));
    }
    c
}

/// Unit of a channel column prefix.
pub fn channel_unit(column: &str) -> &'static str {
    ChannelKind::of(column).unit()
}

/// Where channel column `col` is measured, in words: node number, component name, axis.
pub fn channel_location(col: &str, model: &RotorSpec, node: usize) -> String {
    let node_name = model.discs.iter().find(|d| d.node == node).map(|d| format!(" ({})", d.name)).unwrap_or_default();
    let axis = |c: &str| if c.ends_with("_y") { "y (horizontal)" } else { "z (vertical, gravity along -z)" };
    match col {
        "node_y" | "node_z" => format!("lateral displacement at node {node}{node_name} (run.node), along {}", axis(col)),
        "node_axial" => format!("axial displacement at node {node}{node_name} (run.node), along x"),
        "node_torsion" => format!("torsional deflection at node {node}{node_name} (run.node), about x, relative to the rigid rotation"),
        _ => {
            let a: usize = col.trim_start_matches("amb").split('_').next().and_then(|x| x.parse().ok()).unwrap_or(0);
            let (name, n) = model.ambs.get(a).map(|b| (b.name.as_str(), b.node)).unwrap_or(("?", 0));
            if ChannelKind::of(col) == ChannelKind::Current {
                format!("control current of AMB {name} (ambs[{a}], node {n}), {} axis", axis(col))
            } else {
                format!("journal displacement at AMB {name} (ambs[{a}], node {n}) as its position sensor sees it, along {}", axis(col))
            }
        }
    }
}

/// Which sensor of a `sensors` section reads a channel (and so its SI unit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChannelKind {
    /// A displacement probe at an AMB journal (`amb{a}_y`, `amb{a}_z`) [m]: `sensors.amb_probe`.
    AmbProbe,
    /// A displacement probe at `run.node` (`node_y`, `node_z`, `node_axial`) [m]: `sensors.node_probe`.
    NodeProbe,
    /// A coil-current sensor (`amb{a}_current_y`, `amb{a}_current_z`) [A]: `sensors.current`.
    Current,
    /// The torsional deflection at `run.node` (`node_torsion`) [rad]: `sensors.torsion`.
    Torsion,
}

impl ChannelKind {
    /// The kind of a column of [`channel_columns`], from its name's parts: `node_torsion`, any
    /// other `node_…`, `amb{a}_current_…`, any other `amb{a}_…`.
    pub fn of(column: &str) -> ChannelKind {
        if column == "node_torsion" {
            ChannelKind::Torsion
        } else if column.starts_with("node_") {
            ChannelKind::NodeProbe
        } else if column.split('_').nth(1) == Some("current") {
            ChannelKind::Current
        } else {
            ChannelKind::AmbProbe
        }
    }

    /// Its field in a sweep's `sensors` section.
    pub fn field(self) -> &'static str {
        match self {
            ChannelKind::AmbProbe => "amb_probe",
            ChannelKind::NodeProbe => "node_probe",
            ChannelKind::Current => "current",
            ChannelKind::Torsion => "torsion",
        }
    }

    /// The SI unit of its values.
    pub fn unit(self) -> &'static str {
        match self {
            ChannelKind::Current => "A",
            ChannelKind::Torsion => "rad",
            ChannelKind::AmbProbe | ChannelKind::NodeProbe => "m",
        }
    }
}
