//! Lock-stepped batches (`railsweep run --batch K`) change no result: a sweep of mixed speeds,
//! seeds and spectra, with lanes that lose contact and lanes that fail, gives byte-identical
//! `summary.parquet`, histories and spectra with every job alone (`--batch 1`), with the default
//! batch on two workers and with batches of 3 and of 8 on one; and the batches really shared
//! steps.

use serde_json::Value;

use crate::common::*;

/// Written as text: the axes keep the order of the file (a `json!` map would sort them). The
/// 10 mm dip at 40 m makes the wheels lose contact (3 losses at 350 km/h in `railsweep
/// simulate`); the 1e200 m hump makes the contact Newton fail at the hump (residual ≈ 9e295 N).
fn sweep() -> String {
    format!(
        r#"{{"base": {},
            "axes": {{"speed_kmh": [250, 350],
                      "irregularity": [{{"spectrum": "german_low", "band_m": [1, 50]}},
                                       {{"dip": {{"start_m": 40, "length_m": 1, "depth_m": 0.01}}}},
                                       {{"spectrum": "german_high", "band_m": [1, 50]}},
                                       {{"dip": {{"start_m": 40, "length_m": 1, "depth_m": -1e200}}}}]}},
            "realisations": 2, "seed": 11, "output": {{"history_stride": 3}}}}"#,
        base_job()
    )
}

fn row(out: &std::path::Path, id: u64) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join(format!("jobs/job_{id:06}.json"))).unwrap())
        .unwrap()
}

fn summary_value(row: &Value, name: &str) -> Option<f64> {
    row["summary"].as_array()?.iter().find(|c| c["name"] == name)?["value"].as_f64()
}

#[test]
fn batches_give_the_bytes_of_single_runs_with_failing_and_contact_losing_lanes() {
    let dir = TempDir::new("batch");
    let file = dir.join("sweep.json");
    std::fs::write(&file, sweep()).unwrap();
    let out = |name: &str| dir.join(name);
    // Exit 1: the hump jobs fail.
    run_sweep(
        dir.path(),
        &file,
        &out("single"),
        &["--batch", "1", "--jobs", "2"],
        1,
    );
    run_sweep(dir.path(), &file, &out("default"), &["--jobs", "2"], 1);
    run_sweep(
        dir.path(),
        &file,
        &out("three"),
        &["--batch", "3", "--jobs", "1"],
        1,
    );
    // Eight lanes: two registers of four lanes per row and the products over the strips'
    // non-zeros (with the dense strips where a lane's p or q is not finite).
    run_sweep(
        dir.path(),
        &file,
        &out("eight"),
        &["--batch", "8", "--jobs", "1"],
        1,
    );
    assert_eq!(row_ids(&dir.join("single")), (0..16).collect::<Vec<_>>());
    assert_same_outputs(&dir.join("single"), &dir.join("default"));
    assert_same_outputs(&dir.join("single"), &dir.join("three"));
    assert_same_outputs(&dir.join("single"), &dir.join("eight"));

    // Job ids run over the realisation fastest, then the last axis (irregularity), then speed.
    let single = dir.join("single");
    let mut failed = 0;
    let mut losing = 0;
    for id in 0..16u64 {
        let r = row(&single, id);
        let irregularity = r["params"][1]["value"].as_str().unwrap().to_string();
        if r["status"] == "failed" {
            failed += 1;
            let error = r["error"].as_str().unwrap();
            assert!(error.contains("did not converge"), "job {id}: {error}");
            assert!(irregularity.contains("-1e+200"), "job {id}: {irregularity}");
        } else if summary_value(&r, "contact_loss_count").unwrap() > 0.0 {
            losing += 1;
        }
    }
    assert_eq!(failed, 4, "the hump fails at both speeds, both realisations");
    assert!(
        losing >= 2,
        "the dip loses contact at 350 km/h at least: {losing} jobs"
    );

    // The batches held several lanes at once: more lane steps than batched steps.
    for (name, lanes) in [("default", None), ("three", Some(3)), ("eight", Some(8))] {
        let batches = batch_lines(&dir.join(name));
        assert!(!batches.is_empty(), "{name}: no batch ran");
        let jobs: u64 = batches.iter().map(|l| field(l, "jobs")).sum();
        assert_eq!(jobs, 16, "{name}: every job ran in a batch\n{batches:?}");
        for l in &batches {
            assert!(field(l, "lane_steps") > field(l, "batch_steps"), "{name}: {l}");
            if let Some(k) = lanes {
                assert_eq!(field(l, "lanes"), k, "{name}: {l}");
            }
        }
    }
}

/// The `batch` lines of the run log in `out`.
fn batch_lines(out: &std::path::Path) -> Vec<String> {
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    log.lines()
        .filter(|l| l.starts_with("batch "))
        .map(str::to_string)
        .collect()
}

/// The value of `key=` in a run-log line.
fn field(line: &str, key: &str) -> u64 {
    line.split(' ')
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
        .parse()
        .unwrap()
}

/// The default batch (`--batch auto`) takes 8 lanes for a track configuration of 64 jobs and
/// never more than its jobs per worker; a bad `--batch` is refused with exit 2, naming what is
/// allowed.
#[test]
fn the_default_batch_widens_for_many_jobs() {
    let dir = TempDir::new("batch-auto");
    let sweep = |realisations: u32| {
        format!(
            r#"{{"base": {}, "axes": {{"speed_kmh": [250, 300, 350, 400]}}, "realisations": {realisations},
                "seed": 3, "output": {{"histories": false}}}}"#,
            base_job()
        )
    };
    let lanes = |name: &str, realisations: u32, jobs: &str, batch: Option<&str>| -> Vec<u64> {
        let file = dir.join(&format!("{name}.json"));
        std::fs::write(&file, sweep(realisations)).unwrap();
        let out = dir.join(name);
        let mut extra = vec!["--jobs", jobs];
        if let Some(b) = batch {
            extra.extend(["--batch", b]);
        }
        run_sweep(dir.path(), &file, &out, &extra, 0);
        batch_lines(&out).iter().map(|l| field(l, "lanes")).collect()
    };
    // 64 jobs of one track configuration: 8 lanes on each worker.
    let wide = lanes("wide", 16, "2", None);
    assert!(
        !wide.is_empty() && wide.iter().all(|&l| l == 8),
        "64 jobs: {wide:?}"
    );
    // 12 jobs: 4 lanes; on two workers still 4 (6 jobs each).
    let narrow = lanes("narrow", 3, "2", Some("auto"));
    assert!(
        !narrow.is_empty() && narrow.iter().all(|&l| l == 4),
        "12 jobs: {narrow:?}"
    );
    // 4 jobs on two workers: 2 lanes each, so that neither waits.
    let few = lanes("few", 1, "2", None);
    assert!(!few.is_empty() && few.iter().all(|&l| l == 2), "4 jobs: {few:?}");
    let wide_alone = lanes("wide-alone", 16, "2", Some("1"));
    assert!(wide_alone.is_empty(), "--batch 1 runs no batch: {wide_alone:?}");
    assert_same_outputs(&dir.join("wide"), &dir.join("wide-alone"));
    let file = dir.join("wide.json");
    for bad in ["0", "65", "wide"] {
        let out = dir.join(&format!("bad{bad}"));
        let o = run_sweep(dir.path(), &file, &out, &["--batch", bad], 2);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("--batch") && err.contains("`auto`"),
            "--batch {bad}: {err}"
        );
    }
}
