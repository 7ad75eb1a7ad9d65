//! `railsweep regress` through the real binary: `sweeps/quick.json` passes against the
//! committed baseline `tests/baselines/quick.json`; the same sweep with the rail pad 20 %
//! stiffer fails it; bad input is exit 2. Also the shared quick run of the plot and readme tests.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::common::*;

/// The repository root (the folder CI runs `railsweep run sweeps/quick.json` in).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// `railsweep run sweeps/quick.json` from the repository root, once per test process, into a
/// folder shared by the regress, plot and readme tests (folders of finished test processes
/// are removed first).
pub fn quick_run() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
        const PREFIX: &str = "e2e-quick-shared-";
        for e in fs::read_dir(tmp).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(pid) = name.strip_prefix(PREFIX) {
                if !Path::new("/proc").join(pid).exists() {
                    let _ = fs::remove_dir_all(e.path());
                }
            }
        }
        let dir = tmp.join(format!("{PREFIX}{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        railsweep_ok(
            &repo_root(),
            &["run", "sweeps/quick.json", "--out", dir.to_str().unwrap(), "-q"],
            0,
        );
        dir
    })
}

fn committed_baseline() -> PathBuf {
    repo_root().join("tests/baselines/quick.json")
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn regress(args: &[&str], code: i32) -> std::process::Output {
    let mut a = vec!["regress"];
    a.extend_from_slice(args);
    railsweep_ok(&repo_root(), &a, code)
}

/// The (column, group, speed, n) of every point of a baseline file, in order.
fn keys(path: &Path) -> Vec<(String, String, f64, u64)> {
    let b: Value = serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap();
    b["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["column"].as_str().unwrap().to_string(),
                p["group"].to_string(),
                p["speed_kmh"].as_f64().unwrap(),
                p["n"].as_u64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_quick_sweep_passes_against_the_committed_baseline() {
    let out = quick_run();
    let base = committed_baseline();
    let o = regress(&[out.to_str().unwrap(), "--baseline", base.to_str().unwrap()], 0);
    let text = stdout(&o);
    assert!(
        text.contains("30 points") && text.contains("30 within tolerance") && text.ends_with("-> PASS\n"),
        "{text}"
    );

    // The committed baseline is for exactly sweeps/quick.json, and `--write-baseline` on this
    // run gives the same points (columns, groups, speeds, counts) in the same order.
    let b: Value = serde_json::from_str(&fs::read_to_string(&base).unwrap()).unwrap();
    let sha: String = Sha256::digest(fs::read(repo_root().join("sweeps/quick.json")).unwrap())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(
        b["source"]["sweep_file_sha256"].as_str().unwrap(),
        sha,
        "sweeps/quick.json changed: regenerate tests/baselines/quick.json (see tests/baselines/README.md)"
    );
    assert_eq!(b["format"], "railsweep-baseline/1");
    let dir = TempDir::new("regress-write");
    let fresh = dir.join("fresh.json");
    let o = regress(
        &[
            out.to_str().unwrap(),
            "--baseline",
            fresh.to_str().unwrap(),
            "--write-baseline",
        ],
        0,
    );
    assert!(stdout(&o).contains("30 points of 10 columns"), "{}", stdout(&o));
    // The same points; the order of the columns is not part of a baseline (points match by key).
    let sorted = |mut k: Vec<(String, String, f64, u64)>| {
        k.sort_by(|a, b| (&a.0, &a.1).cmp(&(&b.0, &b.1)).then(a.2.total_cmp(&b.2)));
        k
    };
    assert_eq!(sorted(keys(&fresh)), sorted(keys(&base)));
    // A baseline written from a run passes against that run to rounding: the means are written
    // in the shortest form that round-trips and read back by serde_json to within an ulp.
    let o = regress(
        &[
            out.to_str().unwrap(),
            "--baseline",
            fresh.to_str().unwrap(),
            "--rtol",
            "1e-14",
        ],
        0,
    );
    assert!(stdout(&o).ends_with("-> PASS\n"));
}

#[test]
fn a_20_percent_stiffer_rail_pad_fails_the_baseline() {
    // The crts1 preset's pad stiffness, read from the binary rather than assumed.
    let presets: Value =
        serde_json::from_slice(&railsweep_ok(&repo_root(), &["presets", "--json"], 0).stdout).unwrap();
    let k = presets["tracks"]["crts1"]["rail_pad"]["stiffness_n_per_m"]
        .as_f64()
        .expect("crts1 rail pad stiffness in `presets --json`");
    let mut sweep: Value =
        serde_json::from_str(&fs::read_to_string(repo_root().join("sweeps/quick.json")).unwrap()).unwrap();
    sweep["base"]["set"] = serde_json::json!({"track.rail_pad.stiffness_n_per_m": 1.2 * k});
    let dir = TempDir::new("regress-perturbed");
    let file = write_sweep(&dir, "quick_stiff_pad.json", &sweep);
    let out = dir.join("out");
    run_sweep(dir.path(), &file, &out, &[], 0);
    let base = committed_baseline();
    let o = regress(&[out.to_str().unwrap(), "--baseline", base.to_str().unwrap()], 1);
    let text = stdout(&o);
    assert!(text.ends_with("-> FAIL\n"), "{text}");
    // A stiffer pad lowers the rail deflection (Winkler: w0 ∝ k^(−3/4), ≈ −13 % for +20 %):
    // every rail displacement point moves beyond 2 %.
    let rail: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("rail_disp_max_mm "))
        .collect();
    assert_eq!(rail.len(), 3, "{text}");
    assert!(
        rail.iter().all(|l| l.ends_with("BEYOND") && l.contains("-")),
        "{text}"
    );
    assert!(text.contains("sweep hash differs"), "{text}");
    // Tolerance is what decides: with rtol 0.5 the same run passes.
    let o = regress(
        &[
            out.to_str().unwrap(),
            "--baseline",
            base.to_str().unwrap(),
            "--rtol",
            "0.5",
        ],
        0,
    );
    assert!(stdout(&o).ends_with("-> PASS\n"));
}

#[test]
fn missing_points_fail_and_bad_input_exits_2() {
    let out = quick_run();
    let o = out.to_str().unwrap();
    let base = committed_baseline();
    let b = base.to_str().unwrap();
    let dir = TempDir::new("regress-bad");

    // A baseline point the run does not have (a speed the sweep lacks): exit 1.
    let mut extra: Value = serde_json::from_str(&fs::read_to_string(&base).unwrap()).unwrap();
    let mut p = extra["points"][0].clone();
    p["speed_kmh"] = serde_json::json!(500.0);
    extra["points"].as_array_mut().unwrap().push(p);
    let extra_file = dir.join("extra.json");
    fs::write(&extra_file, serde_json::to_string(&extra).unwrap()).unwrap();
    let r = regress(&[o, "--baseline", extra_file.to_str().unwrap()], 1);
    assert!(stdout(&r).contains("MISSING IN RUN"), "{}", stdout(&r));

    let not_json = dir.join("not.json");
    fs::write(&not_json, "{ nope").unwrap();
    let mut wrong_format = extra.clone();
    wrong_format["format"] = serde_json::json!("something-else/9");
    let wrong = dir.join("wrong.json");
    fs::write(&wrong, serde_json::to_string(&wrong_format).unwrap()).unwrap();
    let missing_dir = dir.join("no-such-run");
    let absent = dir.join("absent.json");
    let w = dir.join("w.json");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![missing_dir.to_str().unwrap(), "--baseline", b],
            "not a folder",
        ),
        (vec![o, "--baseline", absent.to_str().unwrap()], "cannot read"),
        (
            vec![o, "--baseline", not_json.to_str().unwrap()],
            "not a railsweep baseline",
        ),
        (
            vec![o, "--baseline", wrong.to_str().unwrap()],
            "format `something-else/9`",
        ),
        (
            vec![o, "--baseline", b, "--column", "no_such_column"],
            "not in the baseline",
        ),
        (
            vec![o, "--baseline", b, "--group-by", "realisation"],
            "grouped by",
        ),
        (vec![o, "--baseline", b, "--rtol=-1"], "tolerance"),
        (vec![o, "--baseline", b, "--atol", "lots"], "--atol lots"),
        (
            vec![o, "--baseline", b, "--atol", "no_such_column=1"],
            "not one of the compared columns",
        ),
        (
            vec![
                o,
                "--baseline",
                w.to_str().unwrap(),
                "--write-baseline",
                "--column",
                "no_such_column",
            ],
            "no column `no_such_column`",
        ),
        (vec![o, "--baseline"], "--baseline"),
    ];
    for (args, msg) in cases {
        let r = regress(&args, 2);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            err.contains(msg),
            "regress {args:?}: stderr lacks `{msg}`:\n{err}"
        );
    }
    assert!(!dir.join("w.json").exists(), "nothing written on bad input");
}
