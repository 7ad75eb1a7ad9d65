//! Convergence of the Saltelli/Jansen estimators on the Ishigami and g-functions,
//! against closed-form indices. Errors are root-mean-square over 10 fixed seeds of the
//! maximum absolute error over all indices of one kind; the tolerances are a few
//! times the values measured when the test was written (printed with --nocapture).

use crate::common;

use common::*;
use railsweep_sensitivity::analysis::sobol::{analyze, SobolAnalysisOptions, SobolIndices};
use railsweep_sensitivity::design::{sobol, SobolOptions};
use railsweep_sensitivity::Parameter;

const SEEDS: [u64; 10] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10];
const SIZES: [usize; 6] = [256, 512, 1024, 2048, 4096, 8192];

fn run(params: &[Parameter], f: fn(&[f64]) -> f64, n: usize, seed: u64, second: bool) -> SobolIndices {
    let mut opts = SobolOptions::new(n);
    opts.second_order = second;
    let design = sobol(params, seed, &opts).unwrap();
    let y: Vec<f64> = design.values.iter_rows().map(f).collect();
    analyze(&design, &y, &SobolAnalysisOptions::default()).unwrap()
}

fn max_err(est: impl Iterator<Item = f64>, exact: &[f64]) -> f64 {
    est.zip(exact).map(|(e, x)| (e - x).abs()).fold(0.0, f64::max)
}

/// RMS over seeds of the max abs error of (S1, ST, S2) at each N.
fn convergence(params: &[Parameter], f: fn(&[f64]) -> f64, exact: &Exact, second: bool) -> Vec<[f64; 3]> {
    SIZES
        .iter()
        .map(|&n| {
            let mut sq = [0.0; 3];
            for &seed in &SEEDS {
                let r = run(params, f, n, seed, second);
                let e1 = max_err(r.first_order.iter().map(|e| e.value), &exact.s1);
                let et = max_err(r.total_order.iter().map(|e| e.value), &exact.st);
                let e2 = match &r.second_order {
                    Some(s2) => max_err(s2.iter().map(|s| s.estimate.value), &exact.s2),
                    None => 0.0,
                };
                for (s, e) in sq.iter_mut().zip([e1, et, e2]) {
                    *s += e * e;
                }
            }
            sq.map(|s| (s / SEEDS.len() as f64).sqrt())
        })
        .collect()
}

fn report(name: &str, errors: &[[f64; 3]], second: bool) -> [f64; 3] {
    println!("{name}: RMS over {} seeds of max |error|", SEEDS.len());
    println!("{:>6} {:>12} {:>12} {:>12}", "N", "S1", "ST", "S2");
    for (n, e) in SIZES.iter().zip(errors) {
        println!("{n:>6} {:>12.3e} {:>12.3e} {:>12.3e}", e[0], e[1], e[2]);
    }
    let ns: Vec<f64> = SIZES.iter().map(|&n| n as f64).collect();
    let mut rates = [0.0; 3];
    for (k, rate) in rates.iter_mut().enumerate().take(if second { 3 } else { 2 }) {
        let col: Vec<f64> = errors.iter().map(|e| e[k]).collect();
        *rate = log_log_slope(&ns, &col);
    }
    println!(
        "observed rates (slope of log error vs log N): S1 {:.3}, ST {:.3}, S2 {:.3}",
        rates[0], rates[1], rates[2]
    );
    rates
}

#[test]
fn exact_ishigami_values_match_the_literature_digits() {
    let e = ishigami_exact();
    let lit_s1 = [0.3139, 0.4424, 0.0];
    let lit_st = [0.5576, 0.4424, 0.2437];
    for i in 0..3 {
        assert!((e.s1[i] - lit_s1[i]).abs() < 5e-5, "S1[{i}] = {}", e.s1[i]);
        assert!((e.st[i] - lit_st[i]).abs() < 5e-5, "ST[{i}] = {}", e.st[i]);
    }
}

#[test]
fn ishigami_converges() {
    let exact = ishigami_exact();
    let errors = convergence(&ishigami_parameters(), ishigami, &exact, false);
    let rates = report("Ishigami (first/total order, N(d+2) runs)", &errors, false);
    let at = |n: usize| errors[SIZES.iter().position(|&s| s == n).unwrap()];
    println!(
        "max abs error at N=1024: S1 {:.3e}, ST {:.3e}; at N=8192: S1 {:.3e}, ST {:.3e}",
        at(1024)[0],
        at(1024)[1],
        at(8192)[0],
        at(8192)[1]
    );
    // Measured: see README; bounds are ~3x the measured values.
    assert!(at(1024)[0] < TOL_ISHIGAMI_1024[0], "{:?}", at(1024));
    assert!(at(1024)[1] < TOL_ISHIGAMI_1024[1], "{:?}", at(1024));
    assert!(at(8192)[0] < TOL_ISHIGAMI_8192[0], "{:?}", at(8192));
    assert!(at(8192)[1] < TOL_ISHIGAMI_8192[1], "{:?}", at(8192));
    assert!(
        rates[0] < MAX_RATE_ISHIGAMI && rates[1] < MAX_RATE_ISHIGAMI,
        "{rates:?}"
    );
}

#[test]
fn g_function_converges_with_second_order() {
    let exact = g_exact();
    let errors = convergence(&g_parameters(), g_function, &exact, true);
    let rates = report(
        "g-function a = [0, 1, 4.5, 9, 99, 99] (second order, N(2d+2) runs)",
        &errors,
        true,
    );
    let at = |n: usize| errors[SIZES.iter().position(|&s| s == n).unwrap()];
    for k in 0..3 {
        assert!(at(1024)[k] < TOL_G_1024[k], "index kind {k}: {:?}", at(1024));
        assert!(at(8192)[k] < TOL_G_8192[k], "index kind {k}: {:?}", at(8192));
        assert!(rates[k] < MAX_RATE_G, "{rates:?}");
    }
}

// Tolerances: about 3x the errors measured with the seeds above (release build; the
// measured values are printed by the tests and listed in README.md). Measured:
// Ishigami S1 1.32e-2 / 2.80e-3 and ST 6.76e-3 / 9.80e-4 at N = 1024 / 8192, rates
// -0.85 (S1) and -1.23 (ST); g-function S1 5.28e-3 / 7.92e-4, ST 8.42e-3 / 8.50e-4,
// S2 7.78e-3 / 1.25e-3, rates -1.05, -1.09, -1.07.
const TOL_ISHIGAMI_1024: [f64; 2] = [4.0e-2, 2.0e-2];
const TOL_ISHIGAMI_8192: [f64; 2] = [8.5e-3, 3.0e-3];
const MAX_RATE_ISHIGAMI: f64 = -0.6;
const TOL_G_1024: [f64; 3] = [1.6e-2, 2.5e-2, 2.3e-2];
const TOL_G_8192: [f64; 3] = [2.4e-3, 2.6e-3, 3.7e-3];
const MAX_RATE_G: f64 = -0.8;
