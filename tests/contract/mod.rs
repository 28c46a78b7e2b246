//! The dataset contract made whole (issue 38): one regression test for each defect a second
//! hostile probe found: merge copies only what it checked, one manifest per data file, no input
//! ever deleted or written through, stdout and stderr failures handled as data, every setting
//! that can fail checked before the first point. Each test failed on the main of 2026-12-22.

// What the submodules share, through their `use super::*`.
use crate::common::{bin, fast, manifest, names, ok, refused, run_in, scratch, write};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod links;
mod merge;
mod names;
mod paper;
mod parquet;
mod prechecks;
mod streams;
