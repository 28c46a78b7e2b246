//! The safe writing of datasets: where the output goes ([`destination`]: checked, locked, never
//! an input), the partial file and its [`journal`] (so a killed run resumes byte-identical), the
//! record lines ([`records`], laid out as [`format`] says) and their [`columns`], the [`header`]
//! and [`manifest`] written beside the data ([`names`], [`hash`]), the run's [`identity`] that a
//! resume must match, [`shard`]s, the [`parquet`] writer, [`merge`] of shards, and the [`job`]
//! that runs a sweep into all of it; [`crate::fault`] injects crashes for the writers' tests.
//! Read in that order. `sweeps/README.md` documents every field.

pub mod columns;
pub mod destination;
pub mod format;
pub mod hash;
pub mod header;
pub mod identity;
pub mod job;
pub mod journal;
pub mod manifest;
pub mod merge;
pub mod names;
pub mod parquet;
pub mod records;
pub mod shard;

pub use format::Format;
pub use manifest::Manifest;
pub use shard::Shard;
