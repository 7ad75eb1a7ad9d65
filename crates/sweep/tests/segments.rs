//! docs/model.md §3, "Segments and transitions", on full jobs: a CA-mortar stiffness step made
//! as two segments gives the summary of the same step made as a defect over `[X_J, L]` (the
//! form an independent peer code agreed with, VALIDATION.md §9); the per-segment and
//! joint columns are filled for the job's segments and null beyond; the car-body pitch channel
//! is in the history; bad segments are refused naming their field, never a panic.

use std::path::Path;

use railsweep_integrator::System as _;
use railsweep_sweep::job::prepare::prepare;
use railsweep_sweep::job::resolve::{canonical_job, typed};
use railsweep_sweep::job::runner::run_job;
use railsweep_sweep::job::schema::SUMMARY_COLUMNS;
use railsweep_sweep::job::spec::JobSpec;
use serde_json::{json, Value};

fn job(track: Value, extra: Value) -> Result<JobSpec, String> {
    let mut raw = json!({
        "vehicle": "crh380a", "track": track, "speed_kmh": 300,
        "irregularity": {"spectrum": "german_low", "band_m": [1, 50]}, "seed": 7
    });
    if let (Value::Object(m), Value::Object(e)) = (&mut raw, extra) {
        m.extend(e);
    }
    canonical_job(&raw, Path::new("."), "test")
        .and_then(|c| typed(&c, "test"))
        .map_err(|e| e.to_string())
}

/// CRTS II and CRTS II with the CA mortar 10× softer (`E` only), from the bay boundary at
/// 100.1 m (154 bays) to the end of the 199.55 m track.
fn mortar_step_track() -> Value {
    let mut soft = serde_json::to_value(railsweep_model::presets::crts2()).unwrap();
    soft["ca_mortar"]["youngs_modulus_pa"] = json!(9.0e8);
    json!({"segments": [{"start_m": 0, "track": "crts2"}, {"start_m": 100.1, "track": soft}]})
}

#[test]
fn a_mortar_step_as_segments_equals_the_step_as_a_defect() {
    let seg = job(mortar_step_track(), json!({})).unwrap();
    let def = job(
        json!({"preset": "crts2", "defects": [
            {"kind": "ca_mortar", "start_m": 100.1, "length_m": 99.45, "factor": 0.1, "damping_factor": 1.0}
        ]}),
        json!({}),
    )
    .unwrap();
    let (a, b) = (run_job(&seg).unwrap().summary, run_job(&def).unwrap().summary);
    assert!((a.get("track_length_m").unwrap() - 199.55).abs() < 1e-9);
    let mut worst = (0.0f64, "");
    let mut compared = 0;
    for c in SUMMARY_COLUMNS.iter() {
        if c.name.ends_with("_s")
            && c.name != "dt_s"
            && c.name != "window_open_s"
            && c.name != "window_close_s"
        {
            continue; // timings and the Zhai limit
        }
        if let (Some(x), Some(y)) = (a.get(c.name), b.get(c.name)) {
            compared += 1;
            let d = (x - y).abs() / y.abs().max(1e-30);
            if d > worst.0 {
                worst = (d, c.name);
            }
        }
    }
    println!(
        "{compared} columns compared; worst relative difference {:.2e} ({})",
        worst.0, worst.1
    );
    assert!(compared > 100, "{compared}");
    // Two assemblies of one matrix that differ by rounding (crates/model/tests/track_segments.rs:
    // < 1e-14 of the largest entry), stepped 10 000 times. Measured: the track and contact
    // columns within 2e-10, the car-body ones within 3.2e-7 (their peaks are the small dynamic
    // part of suspension forces that carry the static load, so rounding weighs more there).
    // 1e-6 leaves room for that growth and still catches a step misplaced by one bay, which
    // moves the joint's peak force by ~1 % (VALIDATION.md §9).
    assert!(worst.0 < 1e-6, "{} differs by {:e}", worst.1, worst.0);

    // The segment columns: two segments filled, the rest null, and the joint increment.
    for what in [
        "start_m",
        "x_m",
        "slab_disp_max_mm",
        "ca_mortar_stress_max_kpa",
        "subgrade_strain_max",
    ] {
        for k in 0..2 {
            let v = a.get(&format!("seg{k}_{what}"));
            assert!(v.is_some_and(f64::is_finite), "seg{k}_{what}: {v:?}");
        }
        assert_eq!(
            b.get(&format!("seg0_{what}")),
            None,
            "a uniform track has no segment columns"
        );
        assert_eq!(a.get(&format!("seg2_{what}")), None);
    }
    assert_eq!(a.get("seg1_start_m"), Some(100.1));
    let ratio = a
        .get("seg1_joint_force_ratio")
        .expect("the joint is passed inside the window");
    let (joint, far0, far1) = (
        a.get("seg1_joint_contact_force_max_kn").unwrap(),
        a.get("seg0_contact_force_max_kn").unwrap(),
        a.get("seg1_contact_force_max_kn").unwrap(),
    );
    println!("joint peak {joint:.3} kN, far peaks {far0:.3} / {far1:.3} kN, ratio {ratio:.4}");
    assert!((ratio - joint / far0.max(far1)).abs() < 1e-12);
    // The mortar 10× softer carries about the same load through the layer stack, so its
    // compression, the strain, is several times larger (the irregularity loads the two sections
    // differently, hence a factor 3 and not 10).
    let (e0, e1) = (
        a.get("seg0_ca_mortar_strain_max").unwrap(),
        a.get("seg1_ca_mortar_strain_max").unwrap(),
    );
    println!("CA mortar strain {e0:e} / {e1:e}");
    assert!(
        e1 > 3.0 * e0,
        "CA mortar strain at the soft segment {e1:e}, stiff {e0:e}"
    );
    // Each segment's stress uses its own k_ca: σ = k_ca (w_s − w_b) / (b_s/2) = E (w_s − w_b)/h.
    let (s1, e1) = (
        a.get("seg1_ca_mortar_stress_max_kpa").unwrap(),
        a.get("seg1_ca_mortar_strain_max").unwrap(),
    );
    assert!(
        (s1 - 9.0e8 * e1 / 1e3).abs() <= 1e-9 * s1,
        "{s1} kPa vs E ε = {}",
        9.0e8 * e1 / 1e3
    );
}

#[test]
fn a_crts1_to_crts2_job_runs_with_the_pitch_channel_and_rides_in_a_window() {
    let spec = job(
        json!({"segments": [{"start_m": 0, "track": "crts1"}, {"start_m": 65.416, "track": {"preset": "crts2"}}]}),
        json!({"layout": {"track_length_m": 130}, "output": {"history_stride": 1}}),
    )
    .unwrap();
    let out = run_job(&spec).unwrap();
    let s = &out.summary;
    // 13 CRTS I slabs, then 99 CRTS II bays (130 m rounded down to 65.416 + 64.35).
    assert!((s.get("track_length_m").unwrap() - (65.416 + 99.0 * 0.65)).abs() < 1e-9);
    assert_eq!(s.get("window_length_m"), s.get("track_length_m"));
    let pitch = out
        .history
        .column("carbody_pitch_acc_rads2")
        .expect("the pitch channel");
    assert!(pitch.iter().all(|v| v.is_finite()) && pitch.iter().any(|v| *v != 0.0));
    // An explicit window rides over segments of different meshes, its stretch varying from
    // jump to jump (docs/model.md §7, "Segments of different meshes"): the solved system is
    // the largest stretch's, smaller than the whole track.
    let windowed = job(
        json!({"segments": [{"start_m": 0, "track": "crts1"}, {"start_m": 65.416, "track": "crts2"}]}),
        json!({"layout": {"track_length_m": 700, "window": {"behind_m": 160, "ahead_m": 240}}}),
    )
    .unwrap();
    let p = prepare(&windowed).unwrap();
    let map = p.system.window().expect("a moving window");
    let slices = map
        .slices
        .as_ref()
        .expect("a window over segments of different meshes");
    assert!(slices.n_dof.iter().any(|&n| n < slices.n_dof_max));
    assert!(p.system.n_dof() < p.system.train().n_cars() * 10 + p.system.geometry().n_dof());
}

#[test]
fn bad_segments_are_refused_naming_the_field() {
    let cases = [
        (
            json!({"segments": [{"start_m": 0, "track": "crts1"}, {"start_m": 120, "track": "crts2"}]}),
            "track.segments[1].start_m = 120",
        ),
        (
            json!({"segments": [{"start_m": 5, "track": "crts2"}, {"start_m": 65, "track": "crts2"}]}),
            "track.segments[0].start_m = 5",
        ),
        (
            json!({"segments": [{"start_m": 0, "track": "crts2"}, {"start_m": 300, "track": "crts2"}]}),
            "track.segments[1].start_m = 300",
        ),
        (
            json!({"segments": [{"start_m": 0, "track": "crts2"}, {"start_m": 65, "track": "crts9"}]}),
            "track.segments[1].track",
        ),
        (
            json!({"segments": [{"start_m": 0, "track": "crts2"}, {"start_m": 65, "track": "crts2", "x": 1}]}),
            "unknown field `x`",
        ),
        (
            json!({"segments": [{"start_m": 0, "track": "crts2"}, {"start_m": 65, "track": {"preset": "crts2", "defects": [{"kind": "pad_scatter", "cv": 0.1}]}}]}),
            "track.segments[1].track.defects",
        ),
    ];
    for (track, expected) in cases {
        let msg = match job(track, json!({})) {
            Err(e) => e,
            Ok(spec) => prepare(&spec).err().expect("refused").to_string(),
        };
        assert!(msg.contains(expected), "expected `{expected}` in: {msg}");
    }
}
