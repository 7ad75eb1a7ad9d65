//! The moving window (docs/model.md §7, "Moving window") through the binary: bad
//! `layout.window` settings exit 2 naming the field, the value and what is allowed; `plan` and
//! the summary say what was solved.

use serde_json::{json, Value};

use crate::common::*;

fn job_with(layout: Value, track: Value) -> Value {
    json!({
        "vehicle": "crh380a", "track": track, "speed_kmh": 300,
        "irregularity": "none", "dt_s": 2e-4, "mesh": {"n_sub": 2},
        "layout": layout
    })
}

#[test]
fn bad_window_settings_exit_2_naming_the_field() {
    let dir = TempDir::new("window-bad");
    let cases: Vec<(Value, Value, Vec<&str>)> = vec![
        (
            json!({"window": "half"}),
            json!("crts2"),
            vec!["layout.window = \"half\"", "\"full\"", "\"auto\"", "behind_m"],
        ),
        (
            json!({"window": {"ahead_m": -1}}),
            json!("crts2"),
            vec!["layout.window.ahead_m = -1", "a distance >= 0 m"],
        ),
        (
            json!({"window": {"ahead": 40}}),
            json!("crts2"),
            vec!["layout.window.ahead", "unknown field", "ahead_m"],
        ),
        (
            json!({"window": {"ahead_m": 20}, "track_length_m": 300}),
            json!({"preset": "crts2", "defects": [{"kind": "pad_scatter", "cv": 0.2}]}),
            vec!["layout.window", "\"full\" on a track with a pad scatter"],
        ),
        (
            json!({"window": {"ahead_m": 400}, "track_length_m": 300}),
            json!({"segments": [{"start_m": 0, "track": "crts1"}, {"start_m": 100.64, "track": "crts2"}]}),
            vec!["layout.window", "shorter than the", "\"full\""],
        ),
        (
            json!({"window": {"ahead_m": 400}, "track_length_m": 300}),
            json!("crts2"),
            vec!["layout.window", "shorter than the", "\"full\""],
        ),
    ];
    for (i, (layout, track, needles)) in cases.into_iter().enumerate() {
        let name = format!("job{i}.json");
        let path = write_sweep(&dir, &name, &job_with(layout, track));
        let o = railsweep(
            dir.path(),
            &["simulate", "--job", path.to_str().unwrap(), "--out", "o"],
        );
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {stderr}");
        for n in needles {
            assert!(stderr.contains(n), "case {i}: `{n}` missing from: {stderr}");
        }
    }
}

#[test]
fn plan_and_summary_report_the_solved_mesh() {
    let dir = TempDir::new("window-plan");
    // 600 m of crts2 (923 bays = 599.95 m) in a window of 160 m behind + 20 m from the last to
    // the first wheel + 260 m ahead (the default margins), in whole periods, plus the period of
    // a jump.
    let base = job_with(json!({"track_length_m": 600, "window": {}}), json!("crts2"));
    let sweep = write_sweep(
        &dir,
        "s.json",
        &json!({"base": base, "axes": {"speed_kmh": [300]}}),
    );
    let o = railsweep_ok(dir.path(), &["plan", sweep.to_str().unwrap()], 0);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("job 0 solves")
            && text.contains("a moving window of")
            && text.contains("over the 599.95 m track"),
        "{text}"
    );
    let job = write_sweep(&dir, "j.json", &base);
    let o = railsweep_ok(
        dir.path(),
        &[
            "simulate",
            "--job",
            job.to_str().unwrap(),
            "--out",
            "o",
            "--summary-json",
            "-",
        ],
        0,
    );
    let s: Value = serde_json::from_slice(&o.stdout).unwrap();
    let (track, window) = (
        s["track_length_m"].as_f64().unwrap(),
        s["window_length_m"].as_f64().unwrap(),
    );
    assert!((track - 599.95).abs() < 1e-9, "{track}");
    // ⌈(160 + 20 + 260) / 0.65⌉ + 1 = 678 periods; 10 vehicle DOFs and 6 at each of the
    // 678 · 2 + 1 stations (n_sub 2).
    assert!((window - 678.0 * 0.65).abs() < 1e-9, "{window}");
    assert_eq!(
        s["n_dof"].as_u64().unwrap(),
        10 + 6 * (678 * 2 + 1),
        "{}",
        s["n_dof"]
    );
}

/// Zhai's explicit step in a window: the absorbing layers damp the window's end rotations
/// strongly, which lowers the explicit limit (docs/model.md §6, "Damping"). A step the whole
/// track accepts is refused in the window, naming the lower limit and the damping rate; before
/// the check knew the damping, such a job diverged within 470 steps.
#[test]
fn zhai_in_a_window_is_checked_against_the_absorbers_damping() {
    let dir = TempDir::new("window-zhai");
    // The named limit of a refused job (the message's "largest stable dt is …").
    let limit = |layout: Value| {
        let job = json!({
            "vehicle": "crh380a", "track": "crts2", "speed_kmh": 300, "irregularity": "none",
            "dt_s": 1e-3, "method": "zhai", "mesh": {"n_sub": 1}, "layout": layout
        });
        let path = write_sweep(&dir, "zhai.json", &job);
        let o = railsweep(
            dir.path(),
            &["simulate", "--job", path.to_str().unwrap(), "--out", "o"],
        );
        let stderr = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("dt_s") && stderr.contains("largest damping rate"),
            "{stderr}"
        );
        let tail = stderr.split("largest stable dt is ").nth(1).unwrap();
        tail.split_whitespace().next().unwrap().parse::<f64>().unwrap()
    };
    let whole = limit(json!({"track_length_m": 600, "window": "full"}));
    let window = limit(json!({"track_length_m": 600}));
    // Measured: 1.228e-5 s on the whole track, 8.64e-6 s in the window (n_sub 1).
    assert!((1.1e-5..1.3e-5).contains(&whole), "{whole}");
    assert!(
        window < 0.8 * whole && window > 5e-6,
        "window {window}, whole {whole}"
    );
}
