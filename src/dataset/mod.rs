//! The safe writing of datasets: where the output goes ([`destination`]: checked, locked, never
//! an input), the partial file and its [`journal`] (so a killed run resumes byte-identical), the
//! [`records`] and their [`columns`], the [`header`] and [`manifest`] written beside the data
//! ([`names`], [`hash`]), [`shard`]s, the [`parquet`] writer, [`merge`] of shards, and the [`job`]
//! that runs a sweep into all of it; [`crate::fault`] injects crashes for the writers' tests.
//! Read in that order. `sweeps/README.md` documents every field.

pub mod columns;
pub mod destination;
pub mod hash;
pub mod header;
pub mod job;
pub mod journal;
pub mod manifest;
pub mod merge;
pub mod names;
pub mod parquet;
pub mod records;
pub mod shard;

pub use manifest::{Format, Manifest};
pub use records::Record;
pub use shard::Shard;
