//! docs/model.md §7, "Moving window", on a full job: the standard job (crh380a on crts2 at
//! 300 km/h over a German low disturbance profile, 1-50 m, with the default layout: the last
//! wheel 20 m from the track's start, the run ending 30 m before its end) on a 599.95 m track, in
//! the default window, against the whole track made long enough that its own ends no longer
//! matter.
//!
//! The whole track is no reference by itself: waves reach its free ends and come back, so its
//! unfiltered track accelerations depend on where the ends are (the default 199.55 m track is
//! up to 1.1e-2 from the converged values, VALIDATION.md §7). The reference here is the same run
//! with the track 100.1 m longer at both ends (the vehicle, the profile and the observation
//! sections at the same absolute positions): on this layout it is within 5.6e-5 of the same run
//! with the ends 200.2 m farther (VALIDATION.md §7).

use crate::support;

use std::path::Path;

use railsweep_model::irregularity::{GeneratedProfile, IrregularitySpec, Spectrum};
use railsweep_sweep::job::cell::Cell;
use railsweep_sweep::job::runner::run_job;
use railsweep_sweep::job::schema::{Role, Summary};
use railsweep_sweep::job::spec::JobSpec;
use serde_json::{json, Value};

/// Profile sampling, m.
const DX_M: f64 = 0.05;
/// The track of the windowed run (923 whole periods of 0.65 m), and the default layout on it
/// (`RunLayout::DEFAULT`: the last wheel 20 m from the start, the run ending 30 m before the end).
const TRACK_M: f64 = 599.95;
const REAR_START_M: f64 = 20.0;
const END_MARGIN_M: f64 = 30.0;

/// The standard job on `TRACK_M + 2 extra` m with the vehicle and `profile` moved `extra` m on.
fn job(profile: &Path, extra: f64, window: Value) -> JobSpec {
    let raw = json!({
        "vehicle": "crh380a", "track": "crts2", "speed_kmh": 300,
        "irregularity": {"profile_file": profile}, "dt_s": 1e-4,
        "layout": {
            // A hundredth over, so that rounding down to whole periods keeps the last one.
            "track_length_m": TRACK_M + 2.0 * extra + 0.01,
            "rear_wheel_start_m": REAR_START_M + extra,
            "end_margin_m": END_MARGIN_M + extra,
            "window": window
        }
    });
    support::typed_job(&raw)
}

/// One German low realisation, written from absolute position `from_m` on, as a profile file
/// whose x starts at 0.
fn write_profile(profile: &GeneratedProfile, from_m: f64, length_m: f64, path: &Path) {
    let n = (length_m / DX_M).round() as usize;
    let mut text = String::from("x_m,eta_m\n");
    for i in 0..=n {
        let x = i as f64 * DX_M;
        text.push_str(&format!("{x:?},{:?}\n", profile.eval(from_m + x).0));
    }
    std::fs::write(path, text).unwrap();
}

/// The track added at both ends of the converged whole track, m.
const EXTRA_M: f64 = 100.1;

/// A folder `name-PID` holding one German low realisation as the short track's profile file
/// (from [`EXTRA_M`] on) and the long track's (from 0): `(folder, short, long)`.
fn profiles(name: &str) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = IrregularitySpec::single(Spectrum::GermanLow, 1.0, 50.0).unwrap();
    let profile = GeneratedProfile::generate(&spec, 1, TRACK_M + 2.0 * EXTRA_M + 10.0).unwrap();
    let (short, long) = (dir.join("short.csv"), dir.join("long.csv"));
    write_profile(&profile, EXTRA_M, TRACK_M + 5.0, &short);
    write_profile(&profile, 0.0, TRACK_M + 2.0 * EXTRA_M + 5.0, &long);
    (dir, short, long)
}

/// The response columns of a summary with a number (settings and timings left out).
fn responses(s: &Summary) -> Vec<(&'static str, f64)> {
    s.cells()
        .filter(|(c, _)| c.role == Role::Response)
        .filter_map(|(c, v)| match v {
            Cell::F64(x) => Some((c.name, *x)),
            Cell::U64(n) => Some((c.name, *n as f64)),
            _ => None,
        })
        .collect()
}

#[test]
fn the_default_window_gives_the_converged_whole_track_peaks() {
    let (dir, short, long) = profiles("railsweep-window");
    let extra = EXTRA_M;

    let win = run_job(&job(&short, 0.0, json!({}))).unwrap().summary;
    let reference = run_job(&job(&long, extra, json!("full"))).unwrap().summary;
    std::fs::remove_dir_all(&dir).ok();

    // The window is solved (fewer DOFs than even the short whole track), over the same run.
    let get = |s: &Summary, c: &str| s.get(c).unwrap();
    assert!(get(&win, "window_length_m") < 0.75 * get(&win, "track_length_m"));
    assert_eq!(get(&win, "n_steps"), get(&reference, "n_steps"));

    // Every response column within 0.1 % of the converged whole track (measured here at most
    // 3.5e-4, the unfiltered mid-span slab acceleration, and 3.1e-4 the rail's; with 120 m
    // margins such columns are up to 2.0e-3 off, VALIDATION.md §7, so this bound tells the
    // default margins from shorter ones).
    let reference: std::collections::HashMap<_, _> = responses(&reference).into_iter().collect();
    let mut compared = 0;
    for (name, w) in responses(&win) {
        let r = reference[name];
        let rel = if r == w { 0.0 } else { (r - w).abs() / r.abs() };
        eprintln!("{name}: reference {r}, window {w}: {rel:e}");
        assert!(
            rel <= 1e-3,
            "{name}: converged whole track {r}, window {w}: {rel:e}"
        );
        compared += 1;
    }
    assert!(compared > 80, "{compared} response columns compared");
}

/// [`job`] on `track` (positions on that job's track).
fn job_on(profile: &Path, extra: f64, track: Value, window: Value) -> JobSpec {
    let mut raw = serde_json::to_value(job(profile, extra, window)).unwrap();
    raw["track"] = track;
    support::typed_job(&raw)
}

#[test]
fn over_a_void_a_slab_change_and_a_segment_step_the_window_gives_the_converged_whole_track_peaks() {
    // docs/model.md §7, "Defects and segments": the window refactorises while a change is
    // inside it, and over segments of different meshes it takes each stretch's own mesh. In one
    // job: CRTS I unit slabs from 260 m to 360.64 m (20 slabs) between CRTS II (segments of
    // different meshes), a 1.3 m CA void under the observation section (mid-track, in the CRTS I
    // stretch) and a subgrade stiffness step (half the K30 from 399.64 m to the end of the
    // track: inside the window from its arrival to the end of the run), in the default window
    // against the converged whole track of the first test (100.1 m more track at both ends, the
    // changes at the same absolute positions).
    let (dir, short, long) = profiles("railsweep-window-defects");
    let extra = EXTRA_M;
    let track = |x0: f64| {
        json!({"segments": [
            {"start_m": 0, "track": "crts2"},
            {"start_m": 260.0 + x0, "track": "crts1"},
            {"start_m": 360.64 + x0, "track": "crts2"},
            {"start_m": 399.64 + x0, "track": {"preset": "crts2", "subgrade": {
                "k30_n_per_m3": 0.95e8, "damping_ns_per_m2": 9.0e4, "thickness_m": 0.4}}}
        ], "defects": [{"kind": "ca_mortar", "start_m": 299.4 + x0, "length_m": 1.3, "factor": 0.0}]})
    };
    let what = "void, slab change and step";
    let win = run_job(&job_on(&short, 0.0, track(0.0), json!("auto")))
        .unwrap()
        .summary;
    let full = run_job(&job_on(&long, extra, track(extra), json!("full")))
        .unwrap()
        .summary;
    let get = |s: &Summary, c: &str| s.get(c).unwrap();
    assert!(
        get(&win, "window_length_m") < 0.75 * get(&win, "track_length_m"),
        "{what}: windowed"
    );
    assert_eq!(get(&win, "n_steps"), get(&full, "n_steps"));
    let full: std::collections::HashMap<_, _> = responses(&full).into_iter().collect();
    let mut compared = 0;
    for (name, w) in responses(&win) {
        // The first and last segments' sections and far zones lie at their middles and away
        // from their ends, which the longer track moves (the joint zone at the last one's start
        // does not move); the middle segments lie at the same absolute positions; a segment's
        // start and section positions are settings of the track.
        let moved = name.starts_with("seg0_")
            || (name.starts_with("seg3_") && name != "seg3_joint_contact_force_max_kn")
            || (name.starts_with("seg") && (name.ends_with("_start_m") || name.ends_with("_x_m")));
        if moved {
            continue;
        }
        let r = full[name];
        let rel = if r == w { 0.0 } else { (r - w).abs() / r.abs() };
        eprintln!("{what} {name}: converged whole track {r}, window {w}: {rel:e}");
        // Measured at most 2.7e-4 (the unfiltered base acceleration at the slab-end section)
        // over 154 columns, within the defect-free window's 3.5e-4 in the first test: the
        // changes and the change of mesh add no error of their own.
        assert!(
            rel <= 1e-3,
            "{what} {name}: converged whole track {r}, window {w}: {rel:e}"
        );
        compared += 1;
    }
    assert!(compared > 80, "{what}: {compared} response columns compared");
    std::fs::remove_dir_all(&dir).ok();
}
