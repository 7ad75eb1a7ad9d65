//! Helpers shared by the sweep tests: a job written as JSON, resolved the way
//! `railsweep simulate --job` resolves a job file (presets expanded, defaults filled, dotted-path
//! overrides applied) into the typed job the runner takes. Relative paths in the job resolve
//! against the working directory.
#![allow(dead_code)]

pub mod energy;

use std::path::Path;

use railsweep_sweep::job::resolve::{apply_overrides, canonical_job, typed};
use railsweep_sweep::job::spec::JobSpec;
use serde_json::Value;

/// The typed job of `raw`; panics with the resolver's message on a bad job.
pub fn typed_job(raw: &Value) -> JobSpec {
    typed_job_with(raw, &[])
}

/// The typed job of `raw` with each `(dotted path, value)` of `overrides` applied in order, as
/// `--set` applies them; panics with the resolver's message on a bad job or path.
pub fn typed_job_with(raw: &Value, overrides: &[(&str, Value)]) -> JobSpec {
    let mut v = canonical_job(raw, Path::new("."), "test").unwrap_or_else(|e| panic!("{e}"));
    let o: Vec<(String, Value)> = overrides
        .iter()
        .map(|(p, v)| (p.to_string(), v.clone()))
        .collect();
    apply_overrides(&mut v, &o, "test").unwrap_or_else(|e| panic!("{e}"));
    typed(&v, "test").unwrap_or_else(|e| panic!("{e}"))
}
