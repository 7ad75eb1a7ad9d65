//! Cross-check against Python SALib (1.5/1.6): SALib analyses our design matrices and
//! outputs, and its indices must equal ours to rounding. The test FAILS (it does not
//! skip) when `python3` or SALib is missing: install with `python3 -m pip install SALib`.
//! The interpreter can be overridden with the PYTHON environment variable. Each test
//! starts Python once (importing SALib takes a second or two).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use railsweep_sensitivity::analysis::morris::{self, MorrisAnalysisOptions};
use railsweep_sensitivity::analysis::sobol::{self, SobolAnalysisOptions, SobolIndices};
use railsweep_sensitivity::analysis::NonFinite;
use railsweep_sensitivity::design::{self, Design, MorrisOptions, SobolOptions};
use railsweep_sensitivity::qmc::{sobol_points, Scrambling};
use railsweep_sensitivity::{Distribution, Matrix, Parameter};
use serde_json::{json, Value};

/// Relative tolerance of the comparison: |ours − SALib| <= TOL · max(1, |SALib|).
const TOL: f64 = 1e-12;

fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_string())
}

fn require_salib() {
    let out = Command::new(python())
        .args(["-c", "import SALib, numpy, scipy"])
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run `{}` ({e}); install Python 3 and SALib: `python3 -m pip install SALib`",
                python()
            )
        });
    assert!(
        out.status.success(),
        "Python SALib is missing; install it with `python3 -m pip install SALib` (stderr: {})",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A scratch directory removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!(
            "railsweep-sensitivity-salib-{}-{tag}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn path(&self, name: &str) -> String {
        self.0.join(name).display().to_string()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

fn write_matrix(path: &str, m: &Matrix) {
    let mut s = String::new();
    for row in m.iter_rows() {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

fn write_vector(path: &str, y: &[f64]) {
    let s: Vec<String> = y.iter().map(|v| format!("{v:?}")).collect();
    std::fs::write(path, s.join("\n") + "\n").unwrap();
}

/// Runs the SALib script once on a list of tasks; one result per task.
fn run_python(scratch: &Scratch, tasks: Vec<Value>) -> Vec<Value> {
    require_salib();
    let task_file = scratch.path("tasks.json");
    std::fs::write(&task_file, serde_json::to_string(&tasks).unwrap()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/salib_compare.py");
    let out = Command::new(python())
        .arg(&script)
        .arg(&task_file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "SALib script failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let results: Vec<Value> = serde_json::from_slice(&out.stdout).expect("JSON from the SALib script");
    assert_eq!(results.len(), tasks.len());
    results
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Asserts agreement and returns the largest relative difference.
fn compare(what: &str, ours: &[f64], theirs: &[f64]) -> f64 {
    assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
    let mut worst: f64 = 0.0;
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        let rel = (a - b).abs() / b.abs().max(1.0);
        assert!(
            rel <= TOL,
            "{what}[{i}]: ours {a:e}, SALib {b:e}, relative difference {rel:e}"
        );
        worst = worst.max(rel);
    }
    worst
}

/// One Sobol comparison: the design, its outputs and our indices.
struct SobolCase {
    tag: String,
    design: Design,
    y: Vec<f64>,
    ours: SobolIndices,
}

fn sobol_vs_salib(cases: &[SobolCase]) {
    let scratch = Scratch::new(&cases[0].tag);
    let tasks = cases
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let (xp, yp) = (
                scratch.path(&format!("x{k}.csv")),
                scratch.path(&format!("y{k}.csv")),
            );
            write_matrix(&xp, &c.design.values);
            write_vector(&yp, &c.y);
            json!({"kind": "sobol", "y": yp, "d": c.design.dimension(),
                   "second_order": c.ours.second_order.is_some()})
        })
        .collect();
    let results = run_python(&scratch, tasks);
    for (c, salib) in cases.iter().zip(&results) {
        let tag = &c.tag;
        let s1: Vec<f64> = c.ours.first_order.iter().map(|e| e.value).collect();
        let st: Vec<f64> = c.ours.total_order.iter().map(|e| e.value).collect();
        let mut worst = compare(&format!("{tag} S1"), &s1, &floats(&salib["S1"]));
        worst = worst.max(compare(&format!("{tag} ST"), &st, &floats(&salib["ST"])));
        if let Some(s2) = &c.ours.second_order {
            let mine: Vec<f64> = s2.iter().map(|s| s.estimate.value).collect();
            worst = worst.max(compare(&format!("{tag} S2"), &mine, &floats(&salib["S2"])));
        }
        println!("{tag}: largest relative difference to SALib {worst:.2e}");
    }
}

fn sobol_case(
    tag: &str,
    params: &[Parameter],
    f: fn(&[f64]) -> f64,
    opts: &SobolOptions,
    seed: u64,
) -> SobolCase {
    let design = design::sobol(params, seed, opts).unwrap();
    let y: Vec<f64> = design.values.iter_rows().map(f).collect();
    let ours = sobol::analyze(&design, &y, &SobolAnalysisOptions::default()).unwrap();
    SobolCase {
        tag: tag.to_string(),
        design,
        y,
        ours,
    }
}

#[test]
fn sobol_indices_equal_salib() {
    let cases = vec![
        sobol_case(
            "ishigami-N1024-second-order",
            &ishigami_parameters(),
            ishigami,
            &SobolOptions::new(1024).with_second_order(),
            2024,
        ),
        sobol_case(
            "ishigami-N4096",
            &ishigami_parameters(),
            ishigami,
            &SobolOptions::new(4096),
            2025,
        ),
        sobol_case(
            "g-function-N512-second-order",
            &g_parameters(),
            g_function,
            &SobolOptions::new(512).with_second_order(),
            7,
        ),
    ];
    sobol_vs_salib(&cases);
}

#[test]
fn dropped_groups_equal_salib_on_the_remaining_rows() {
    let design = design::sobol(
        &ishigami_parameters(),
        5,
        &SobolOptions::new(256).with_second_order(),
    )
    .unwrap();
    let mut y: Vec<f64> = design.values.iter_rows().map(ishigami).collect();
    let step = 2 * 3 + 2;
    y[10 * step + 3] = f64::NAN;
    y[77 * step] = f64::INFINITY;
    let options = SobolAnalysisOptions {
        non_finite: NonFinite::DropGroup,
        ..Default::default()
    };
    let ours = sobol::analyze(&design, &y, &options).unwrap();
    assert_eq!(ours.dropped_base_samples, vec![10, 77]);
    assert_eq!(ours.base_samples_used, 254);
    let keep: Vec<usize> = (0..256)
        .filter(|g| ![10, 77].contains(g))
        .flat_map(|g| g * step..(g + 1) * step)
        .collect();
    let kept = Design {
        values: design.values.select_rows(&keep),
        unit: design.unit.select_rows(&keep),
        ..design.clone()
    };
    let kept_y: Vec<f64> = keep.iter().map(|&i| y[i]).collect();
    sobol_vs_salib(&[SobolCase {
        tag: "dropped-groups".into(),
        design: kept,
        y: kept_y,
        ours,
    }]);
}

#[test]
fn saltelli_layout_equals_salib_sample() {
    // Unscrambled, SALib's rows are the raw Joe–Kuo points laid out by its scheme.
    let cases = [(3usize, 16usize, true), (4, 32, false)];
    let scratch = Scratch::new("layout");
    let tasks = cases
        .iter()
        .enumerate()
        .map(|(k, &(d, n, second))| {
            json!({"kind": "sobol_sample", "d": d, "n": n, "second_order": second,
                   "out": scratch.path(&format!("x{k}.csv"))})
        })
        .collect();
    run_python(&scratch, tasks);
    for (k, &(d, n, second)) in cases.iter().enumerate() {
        let text = std::fs::read_to_string(scratch.path(&format!("x{k}.csv"))).unwrap();
        let theirs: Vec<Vec<f64>> = text
            .lines()
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect();
        let ours = design::saltelli_rows(&sobol_points(2 * d, n, Scrambling::None).unwrap(), second);
        assert_eq!(ours.rows(), theirs.len());
        assert_eq!(ours.rows(), n * if second { 2 * d + 2 } else { d + 2 });
        for (i, row) in theirs.iter().enumerate() {
            assert_eq!(
                ours.row(i),
                row.as_slice(),
                "row {i} (d = {d}, second order {second})"
            );
        }
    }
}

#[test]
fn morris_measures_equal_salib() {
    let parameters = vec![
        Parameter::new("u", Distribution::Uniform { min: -2.0, max: 3.0 }),
        Parameter::new("n", Distribution::Normal { mean: 1.0, std: 0.5 }),
        Parameter::new(
            "t",
            Distribution::Triangular {
                min: 0.0,
                mode: 0.2,
                max: 1.0,
            },
        ),
        Parameter::new(
            "l",
            Distribution::LogNormal {
                median: 2.0,
                sigma_ln: 0.3,
            },
        ),
        Parameter::new("k", Distribution::Discrete(vec![1.0, 2.0, 5.0])),
    ];
    let f = |x: &[f64]| x[0].sin() * x[1] + x[2] * x[2] * x[3] + 0.3 * x[4] * x[0] + x[3].ln();
    let scratch = Scratch::new("morris");
    let levels = [4usize, 6, 8];
    let mut ours = Vec::new();
    let mut tasks = Vec::new();
    for (k, &p) in levels.iter().enumerate() {
        let mut opts = MorrisOptions::new(40);
        opts.levels = p;
        let design = design::morris(&parameters, 99 + p as u64, &opts).unwrap();
        let y: Vec<f64> = design.values.iter_rows().map(f).collect();
        ours.push(morris::analyze(&design, &y, &MorrisAnalysisOptions::default()).unwrap());
        let (xp, yp) = (
            scratch.path(&format!("x{k}.csv")),
            scratch.path(&format!("y{k}.csv")),
        );
        write_matrix(&xp, &design.values);
        write_vector(&yp, &y);
        tasks.push(json!({"kind": "morris", "x": xp, "y": yp, "d": parameters.len(), "levels": p}));
    }
    let results = run_python(&scratch, tasks);
    for ((p, ours), salib) in levels.iter().zip(&ours).zip(&results) {
        let mut worst = compare("mu", &ours.mu, &floats(&salib["mu"]));
        worst = worst.max(compare("mu_star", &ours.mu_star, &floats(&salib["mu_star"])));
        worst = worst.max(compare("sigma", &ours.sigma, &floats(&salib["sigma"])));
        println!("morris p = {p}: largest relative difference to SALib {worst:.2e}");
    }
}
