//! `track.defects` through the real binary (docs/model.md §3, "Local defects"): a job with
//! defects runs, `plan` accepts a sweep over `track.defects[0].length_m`, and bad defects are
//! refused with exit 2 naming field, value and what is allowed — by `simulate` and by `plan`.

use serde_json::{json, Value};

use crate::common::{assert_refused, base_job, railsweep_ok, simulate_job as simulate, write_sweep, TempDir};

/// The fast base job (crts2, 70 m) with `defects` on its track.
fn job_with(defects: Value) -> Value {
    let mut j = base_job();
    j["track"] = json!({"preset": "crts2", "defects": defects});
    j
}

#[test]
fn a_job_with_defects_runs_and_a_sweep_varies_them_by_index() {
    let defects = json!([
        {"kind": "ca_mortar", "start_m": 34.0, "length_m": 1.3, "factor": 0.0},
        {"kind": "rail_pad", "fasteners": [52], "factor": 0.0},
        {"kind": "subgrade", "start_m": 20.0, "length_m": 10.0, "factor": 0.5},
        {"kind": "pad_scatter", "cv": 0.2}
    ]);
    let o = simulate("defects-ok", &job_with(defects.clone()));
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let s: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(s["contact_force_max_kn"].as_f64().unwrap() > 0.0);

    let dir = TempDir::new("defects-plan");
    let sweep = json!({
        "base": job_with(defects),
        "axes": {"track.defects[0].length_m": [0.0, 0.629, 1.258], "track.defects[3].cv": [0.1, 0.3]},
        "realisations": 2, "seed": 5
    });
    let path = write_sweep(&dir, "s.json", &sweep);
    let o = railsweep_ok(dir.path(), &["plan", path.to_str().unwrap()], 0);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("12 jobs") && text.contains("track.defects[0].length_m"),
        "{text}"
    );
}

/// Refused by `simulate` (exit 2) and by `plan` (exit 2), stderr naming each needle.
fn refused(name: &str, defects: Value, needles: &[&str]) {
    assert_refused(name, job_with(defects), needles);
}

#[test]
fn bad_defects_are_refused_naming_field_value_and_what_is_allowed() {
    refused(
        "defects-negative",
        json!([{"kind": "subgrade", "start_m": 10.0, "length_m": 5.0, "factor": -0.2}]),
        &["track.defects[0].factor = -0.2", "a finite factor >= 0"],
    );
    refused(
        "defects-overlap",
        json!([
            {"kind": "ca_mortar", "start_m": 30.0, "length_m": 2.0, "factor": 0.0},
            {"kind": "ca_mortar", "start_m": 31.0, "length_m": 2.0, "factor": 0.5}
        ]),
        &["track.defects[1] = [31, 33] m", "not overlapping defects[0]"],
    );
    refused(
        "defects-outside",
        json!([{"kind": "ca_mortar", "start_m": 69.0, "length_m": 2.0, "factor": 0.0}]),
        &["track.defects[0].length_m = 2", "inside the track [0, 69.55] m"],
    );
    refused(
        "defects-fastener",
        json!([{"kind": "rail_pad", "fasteners": [3, 107], "factor": 0.0}]),
        &["track.defects[0].fasteners = 107", "from 0 to 106"],
    );
    refused(
        "defects-pad-overlap",
        json!([
            {"kind": "rail_pad", "fasteners": [3, 4], "factor": 0.0},
            {"kind": "rail_pad", "fasteners": [4], "factor": 0.5}
        ]),
        &["track.defects[1]", "fastener 4 also in defects[0]"],
    );
    refused(
        "defects-kind",
        json!([{"kind": "void", "start_m": 1.0}]),
        &["unknown variant `void`", "ca_mortar"],
    );
}
