//! The single integration-test binary (linking wgpu once). One module per area.

mod common;

/// Element matrices, assembly structure, mass properties, validation of model files.
mod model;

/// Modal analysis against analytic beams, rods and the gyroscopic disc.
mod modal;

/// AMB force law and static equilibrium.
mod amb;

/// Crack mechanics: Tada functions, flexibility oracles, closure line, tables, cracked element.
mod crack;

/// Full-order reference simulation.
mod sim;

/// GPU backend: the reduced kernel on an adapter against its f32 mirror, bit for bit (lavapipe in CI).
mod gpu;

/// The reduced kernel without a device: naga validation, same-named twins, generated offsets, layouts, exact SPIR-V.
mod kernel;

/// `scripts/gpu-check.sh --quick` (the one-call hardware check) on the binaries under test.
mod gpu_check;

/// The binary: exit codes, JSON output.
mod cli;

/// Hostile and generated input: refusals name the field, flagged results, bounded memory and time.
mod reliability;

/// Sweep files, `run` on both backends, `adapters`.
mod sweep;

/// Sampled designs, JSON Lines datasets, shards, merge, resume.
mod dataset;

/// Dataset I/O that never loses or mixes data: inputs, devices, locks, kills, checked resume and merge.
mod output;

/// Measurement-like datasets: keyphasor phases, the sensor model's statistics, targets, splits, labels.
mod measured;

/// Scale-out on a real single-node Slurm (job arrays, dependent merge, killed task resumed).
mod slurm;

/// Reduced (modal) model: static exactness, frequencies, f32 mirror, chunking, vs the full order.
mod reduced;

/// `--format parquet`: values, schema, stored manifest, determinism, merge, kills and resume, streams.
mod parquet;

/// `identify`: cracks from full-order AMB signals, a healthy rotor healthy, bad input refused.
mod identify;

/// The dataset contract made whole (issue 38): merge, manifests, links, streams, prechecks, paper.
mod contract;
