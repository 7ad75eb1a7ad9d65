//! The sweep files shipped in `sweeps/` are valid (`plan` exits 0 on each), `sweeps/smoke.json`
//! runs, and the format example in the `sweep_file` docs is `sweeps/example.json`.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::*;

fn sweeps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps")
}

#[test]
fn shipped_sweeps_plan_and_smoke_runs() {
    let dir = TempDir::new("shipped");
    let mut files: Vec<PathBuf> = std::fs::read_dir(sweeps_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(
        files.iter().any(|p| p.ends_with("example.json")) && files.iter().any(|p| p.ends_with("smoke.json"))
    );
    for f in &files {
        let out = railsweep_ok(dir.path(), &["plan", f.to_str().unwrap()], 0);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains(" jobs = ") && text.contains("every job validated"),
            "{}: {text}",
            f.display()
        );
        // `plan --count` (what scripts/slurm/submit.sh reads) prints the same count.
        let count = railsweep_ok(dir.path(), &["plan", "--count", f.to_str().unwrap()], 0);
        let n = String::from_utf8_lossy(&count.stdout).trim().to_string();
        assert!(
            text.contains(&format!(": {n} jobs = ")),
            "{}: --count {n} vs {text}",
            f.display()
        );
    }
    // A segment's structure swept by preset name is shown (and written in the job table) by
    // that name, as the top-level `track` is.
    let transition = sweeps_dir().join("transition.json");
    let plan = railsweep_ok(dir.path(), &["plan", transition.to_str().unwrap()], 0);
    let text = String::from_utf8_lossy(&plan.stdout);
    assert!(
        text.contains("track.segments[0].track (utf8): crts1, crts2") && !text.contains("\"ca_mortar\""),
        "{text}"
    );
    let out = dir.join("smoke");
    let smoke = sweeps_dir().join("smoke.json");
    run_sweep(dir.path(), &smoke, &out, &[], 0);
    assert_eq!(row_ids(&out), vec![0, 1, 2, 3]);
}

#[test]
fn the_documented_example_is_the_shipped_one() {
    let src = include_str!("../../crates/sweep/src/plan/sweep_file.rs");
    let start = src.find("//! ```json\n").expect("a json block in the docs") + "//! ```json\n".len();
    let end = start + src[start..].find("//! ```\n").unwrap();
    let doc: String = src[start..end]
        .lines()
        .map(|l| l.strip_prefix("//!").unwrap_or(l).trim_start())
        .collect();
    let doc: Value = serde_json::from_str(&doc).expect("the documented example is JSON");
    let shipped: Value =
        serde_json::from_str(&std::fs::read_to_string(sweeps_dir().join("example.json")).unwrap()).unwrap();
    assert_eq!(
        doc, shipped,
        "the example in sweep_file.rs differs from sweeps/example.json"
    );
}
