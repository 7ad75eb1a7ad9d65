//! The vibration analysis through the real binary (docs/vibration.md §15): `simulate` writes
//! `spectra.parquet` with band levels and PSDs, the reference `a0` shifts every level by
//! exactly `20 log10` of its ratio, a sweep writes one spectra file per job, and bad vibration
//! settings exit 2 naming the field, the value and what is allowed (`simulate` lists every
//! problem of a job, one a line, after one heading line).

use railsweep_sweep::job::cell::Cell;
use railsweep_sweep::output::read::Table;
use serde_json::json;

use crate::common::*;

/// A short job whose window (0.36 s) resolves bands from 50 Hz: crts2 at 300 km/h on a 130 m
/// track, dt 2e-4 s, n_sub 2 (default highest band 125 Hz).
const JOB: &[&str] = &[
    "simulate",
    "--speed-kmh",
    "300",
    "--dt-s",
    "2e-4",
    "--n-sub",
    "2",
    "--track-length-m",
    "130",
    "--irregularity",
    r#"{"spectrum":"german_low","band_m":[1,50]}"#,
    "--seed",
    "3",
];

fn run(dir: &TempDir, name: &str, extra: &[&str]) -> (Table, serde_json::Value) {
    let out = dir.join(name);
    let mut a = JOB.to_vec();
    a.extend_from_slice(extra);
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    railsweep_ok(dir.path(), &a, 0);
    let t = Table::read_parquet(&out.join("spectra.parquet")).unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (t, s["summary"].clone())
}

fn text(t: &Table, c: &str, r: usize) -> String {
    match &t.column(c).unwrap()[r] {
        Cell::Utf8(s) => s.clone(),
        other => panic!("{c}: {other:?}"),
    }
}

fn num(t: &Table, c: &str, r: usize) -> Option<f64> {
    match &t.column(c).unwrap()[r] {
        Cell::F64(v) => Some(*v),
        Cell::Null => None,
        other => panic!("{c}: {other:?}"),
    }
}

#[test]
fn simulate_writes_band_levels_and_psds_and_a0_shifts_levels_exactly() {
    let dir = TempDir::new("vibration-simulate");
    let (t, s) = run(&dir, "a", &[]);
    let names = t.names().to_vec();
    for c in [
        "job_id",
        "section",
        "channel",
        "kind",
        "band_center_hz",
        "band_low_hz",
        "band_high_hz",
        "level_db",
        "frequency_hz",
        "psd",
    ] {
        assert!(names.iter().any(|n| n == c), "no column {c}: {names:?}");
    }
    let thirds: Vec<usize> = (0..t.n_rows())
        .filter(|&r| text(&t, "kind", r) == "third_octave")
        .collect();
    let psds: Vec<usize> = (0..t.n_rows())
        .filter(|&r| text(&t, "kind", r) == "psd")
        .collect();
    // 2 sections (crts2: fastener, midspan) × 3 layers × bands 50–125 Hz (5).
    assert_eq!(thirds.len(), 2 * 3 * 5);
    assert!(!psds.is_empty());
    for &r in &thirds {
        let (lo, c, hi) = (
            num(&t, "band_low_hz", r).unwrap(),
            num(&t, "band_center_hz", r).unwrap(),
            num(&t, "band_high_hz", r).unwrap(),
        );
        assert!(lo < c && c < hi && num(&t, "psd", r).is_none());
        assert_eq!(num(&t, "level_reference_m_s2", r), Some(1e-6));
    }
    let channels: std::collections::BTreeSet<String> = psds.iter().map(|&r| text(&t, "channel", r)).collect();
    for c in [
        "rail_acc_ms2",
        "slab_acc_ms2",
        "base_acc_ms2",
        "contact_force_w1_kn",
        "carbody_acc_ms2",
    ] {
        assert!(channels.contains(c), "no PSD of {c}: {channels:?}");
    }
    assert_eq!(s["level_lowest_band_hz"], json!(50.0));
    assert_eq!(s["level_highest_band_hz"], json!(125.0));
    assert_eq!(s["limit_set"], json!("gb_t_5599"));
    assert!(s["limit_check_detail"].as_str().unwrap().contains("unconfirmed"));
    assert!(s["rail_acc_overall_db"].as_f64().unwrap() > s["base_acc_overall_db"].as_f64().unwrap());

    // a0 = 1e-5 (older practice) reads 20 dB lower in every band, nothing else changes.
    let (t5, s5) = run(&dir, "b", &["--set", "vibration.reference_m_s2=1e-5"]);
    assert_eq!(t5.n_rows(), t.n_rows());
    for &r in &thirds {
        let d = num(&t, "level_db", r).unwrap() - num(&t5, "level_db", r).unwrap();
        // 20 log10(10) in floating point: measured within 1e-13 dB.
        assert!((d - 20.0).abs() < 1e-9, "row {r}: {d}");
    }
    assert_eq!(s5["level_reference_ms2"], json!(1e-5));
    assert_eq!(s5["contact_force_q9985_max_kn"], s["contact_force_q9985_max_kn"]);
}

#[test]
fn a_sweep_writes_one_spectra_file_per_job() {
    let dir = TempDir::new("vibration-sweep");
    let sweep = write_sweep(
        &dir,
        "s.json",
        &json!({"base": base_job(), "axes": {"speed_kmh": [250, 300]}, "output": {"histories": false}}),
    );
    let out = dir.join("out");
    run_sweep(dir.path(), &sweep, &out, &[], 0);
    let files = files_of(&out, "spectra");
    assert_eq!(files.len(), 2, "{files:?}");
    let t = Table::read_parquet(&files[1]).unwrap();
    assert!(t.column("job_id").unwrap().iter().all(|c| *c == Cell::U64(1)));
}

#[test]
fn bad_vibration_settings_exit_2_naming_field_value_and_allowed() {
    let dir = TempDir::new("vibration-bad");
    let cases: &[(&str, &[&str])] = &[
        (
            "vibration.limit_set=uic_999",
            &[
                "vibration.limit_set",
                "uic_999",
                "gb_t_5599",
                "en_14363",
                "fra_49cfr213",
            ],
        ),
        (
            "vibration.reference_m_s2=0",
            &["vibration.reference_m_s2", "= 0", "> 0 m/s²"],
        ),
        (
            "vibration.reference_m_s2=-1e-6",
            &["vibration.reference_m_s2", "-0.000001", "> 0 m/s²"],
        ),
        (
            r#"vibration.sections=[{"name":"midspan","x_m":500}]"#,
            &["vibration.sections[0].x_m = 500", "0 to 130 m"],
        ),
        (
            "vibration.highest_band_hz=2000",
            &[
                "vibration.highest_band_hz",
                "2000",
                "1 Hz to 400 Hz",
                "dt_s = 0.0002",
            ],
        ),
        (
            "vibration.highest_band_hz=300",
            &["vibration.highest_band_hz", "300", "nominal"],
        ),
        (
            r#"vibration.sections=[{"name":"slab_end"}]"#,
            &["vibration.sections[0].name = slab_end", "unit slabs"],
        ),
        (
            "vibration.sperling_window_s=0",
            &["vibration.sperling_window_s", "> 0 s"],
        ),
    ];
    for (set, needles) in cases {
        let out = dir.join("out");
        let mut a = JOB.to_vec();
        a.extend_from_slice(&["--set", set, "--out", out.to_str().unwrap()]);
        let o = railsweep(dir.path(), &a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{set}: `{n}` not in: {err}");
        }
        assert!(!out.join("spectra.parquet").exists(), "{set} wrote outputs");
    }
    // A sweep names the same field before anything runs.
    let sweep = write_sweep(
        &dir,
        "bad.json",
        &json!({"base": base_job(), "axes": {"vibration.limit_set": ["gb_t_5599", "nope"]}}),
    );
    let o = railsweep(dir.path(), &["plan", sweep.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("vibration.limit_set") && err.contains("nope"),
        "{err}"
    );
}
