//! Sobol analysis: bootstrap intervals, error handling, non-finite policy.

use crate::common;

use common::*;
use railsweep_sensitivity::analysis::sobol::{analyze, analyze_layout, SobolAnalysisOptions};
use railsweep_sensitivity::analysis::{Bootstrap, NonFinite};
use railsweep_sensitivity::design::{self, LhsOptions, SobolOptions};
use railsweep_sensitivity::AnalysisError;

#[test]
fn bootstrap_is_seeded_and_covers_the_exact_values() {
    let des = design::sobol(
        &ishigami_parameters(),
        3,
        &SobolOptions::new(2048).with_second_order(),
    )
    .unwrap();
    let y: Vec<f64> = des.values.iter_rows().map(ishigami).collect();
    let opts = SobolAnalysisOptions {
        bootstrap: Some(Bootstrap::new(400, 0.95, 9)),
        ..Default::default()
    };
    let a = analyze(&des, &y, &opts).unwrap();
    let b = analyze(&des, &y, &opts).unwrap();
    assert_eq!(a, b, "reruns give identical intervals");
    let exact = ishigami_exact();
    for i in 0..3 {
        for (est, truth) in [(a.first_order[i], exact.s1[i]), (a.total_order[i], exact.st[i])] {
            let ci = est.interval.unwrap();
            assert!(ci.low <= est.value && est.value <= ci.high);
            // Bootstrap of a QMC design is conservative: the interval holds the truth.
            assert!(ci.low <= truth && truth <= ci.high, "{truth} outside {ci:?}");
            assert!((est.value - truth).abs() <= ci.half_width);
        }
    }
    let s13 = a.second(0, 2).unwrap();
    let ci = s13.interval.unwrap();
    assert!(
        ci.low <= exact.s2[1] && exact.s2[1] <= ci.high,
        "S13 {:?} vs {}",
        ci,
        exact.s2[1]
    );
    assert_eq!(a.second(2, 0), a.second(0, 2));
    let c = analyze(
        &des,
        &y,
        &SobolAnalysisOptions {
            bootstrap: Some(Bootstrap::new(400, 0.95, 10)),
            ..Default::default()
        },
    )
    .unwrap();
    assert_ne!(c.first_order[0].interval, a.first_order[0].interval);
    assert_eq!(c.first_order[0].value, a.first_order[0].value);
}

#[test]
fn errors_name_what_is_wrong() {
    let des = design::sobol(&ishigami_parameters(), 3, &SobolOptions::new(8)).unwrap();
    let y: Vec<f64> = des.values.iter_rows().map(ishigami).collect();
    let none = SobolAnalysisOptions::default();
    // Length mismatch.
    let err = analyze(&des, &y[..39], &none).unwrap_err();
    assert!(
        matches!(err, AnalysisError::LengthMismatch { actual: 39, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("multiple of 5"), "{err}");
    // Design too small for a bootstrap.
    let err = analyze(
        &des,
        &y,
        &SobolAnalysisOptions {
            bootstrap: Some(Bootstrap::default()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err,
        AnalysisError::TooSmallForBootstrap {
            groups: 8,
            min: 10,
            group: "base sample"
        }
    );
    // Too few resamples for the percentile interval.
    let big = design::sobol(&ishigami_parameters(), 3, &SobolOptions::new(64)).unwrap();
    let yb: Vec<f64> = big.values.iter_rows().map(ishigami).collect();
    let err = analyze(
        &big,
        &yb,
        &SobolAnalysisOptions {
            bootstrap: Some(Bootstrap::new(10, 0.95, 1)),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err,
        AnalysisError::TooFewResamples {
            resamples: 10,
            min: 40,
            confidence: 0.95
        }
    );
    let err = analyze(
        &big,
        &yb,
        &SobolAnalysisOptions {
            bootstrap: Some(Bootstrap::new(100, 1.0, 1)),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(err, AnalysisError::InvalidConfidence { value: 1.0 });
    // Constant output.
    let err = analyze(&des, &vec![2.5; 40], &none).unwrap_err();
    assert_eq!(err, AnalysisError::ConstantOutput { n: 40, value: 2.5 });
    // Wrong design kind.
    let lhs = design::lhs(&ishigami_parameters(), 1, &LhsOptions::new(40)).unwrap();
    assert!(matches!(
        analyze(&lhs, &y, &none),
        Err(AnalysisError::WrongMethod {
            expected: "sobol",
            found: "lhs"
        })
    ));
    // The layout function checks the second-order flag through the length (20 values
    // are 4 groups of d + 2 = 5 but not a multiple of 2d + 2 = 8).
    let err = analyze_layout(&des.names(), true, &y[..20], &none).unwrap_err();
    assert!(matches!(err, AnalysisError::LengthMismatch { .. }), "{err}");
}

#[test]
fn non_finite_outputs_are_refused_or_their_groups_dropped() {
    let des = design::sobol(&ishigami_parameters(), 4, &SobolOptions::new(64)).unwrap();
    let mut y: Vec<f64> = des.values.iter_rows().map(ishigami).collect();
    y[5 * 5 + 2] = f64::NAN;
    y[5 * 9] = f64::NEG_INFINITY;
    let err = analyze(&des, &y, &SobolAnalysisOptions::default()).unwrap_err();
    // (NaN != NaN, so compare the message.)
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            AnalysisError::NonFinite {
                row: 27,
                count: 2,
                ..
            }
        ),
        "{msg}"
    );
    assert!(
        msg.contains("y[27] = NaN") && msg.contains("NonFinite::DropGroup") && msg.contains("base sample"),
        "{msg}"
    );
    let res = analyze(
        &des,
        &y,
        &SobolAnalysisOptions {
            non_finite: NonFinite::DropGroup,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(res.dropped_base_samples, vec![5, 9]);
    assert_eq!(res.base_samples_used, 62);
    // Dropping everything but one group is refused.
    let mut bad = y.clone();
    for (g, chunk) in bad.chunks_mut(5).enumerate() {
        if g > 0 {
            chunk[0] = f64::NAN;
        }
    }
    let err = analyze(
        &des,
        &bad,
        &SobolAnalysisOptions {
            non_finite: NonFinite::DropGroup,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err,
        AnalysisError::TooFewLeft {
            kept: 1,
            min: 2,
            group: "base sample"
        }
    );
}
