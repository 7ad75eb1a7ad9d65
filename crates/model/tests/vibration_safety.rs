//! Percentiles, wheel-force statistics and limit sets (docs/vibration.md §9–§11).
//!
//! Exact answers: the type-7 percentile of the ramp `x_i = i` is `(n − 1) p/100`; of a seeded
//! uniform sample it is `p/100` within its sampling error; a sine `ΔP sin θ` has the quantile
//! `ΔP sin(π(p/100 − ½))`, so over whole periods `Q_0.15% = P0 − ΔP cos(0.0015 π)`.

use crate::support;

use std::f64::consts::PI;

use railsweep_model::vibration::*;
use railsweep_model::ModelError;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use support::{assert_field, sine, uniform_noise};

#[test]
fn percentiles_of_a_shuffled_ramp_are_exact() {
    let mut x: Vec<f64> = (0..10_001).map(|i| i as f64).collect();
    x.shuffle(&mut ChaCha8Rng::seed_from_u64(5));
    let q = percentiles(&x, &[0.0, 0.15, 50.0, 99.85, 100.0]).unwrap();
    assert_eq!(q, vec![0.0, 15.0, 5000.0, 9985.0, 10000.0]);
    // Between order statistics: n = 1000, h = 999 × 0.9985 = 997.5015.
    let y: Vec<f64> = (0..1000).rev().map(|i| i as f64).collect();
    assert!((percentile(&y, 99.85).unwrap() - 997.5015).abs() < 1e-9);
    assert_eq!(percentile(&[3.0], 42.0).unwrap(), 3.0);
}

#[test]
fn percentiles_of_a_uniform_sample() {
    // U(0, 1), n = 1e6: Q(p) has standard error √(p(1 − p)/n) = 3.9e-5 at p = 0.9985 and
    // 0.0015; 2e-4 is 5 of it.
    let x: Vec<f64> = uniform_noise(1_000_000, 1.0 / 12f64.sqrt(), 9)
        .iter()
        .map(|v| v + 0.5)
        .collect();
    let q = percentiles(&x, &[0.15, 99.85]).unwrap();
    assert!(
        (q[0] - 0.0015).abs() < 2e-4 && (q[1] - 0.9985).abs() < 2e-4,
        "{q:?}"
    );
}

#[test]
fn wheel_load_reduction_of_a_low_frequency_swing() {
    // P0 = 80 kN; 2 Hz swing of 30 kN (passes the 20 Hz low-pass: gain 1 − 1e-8) and a 200 Hz
    // ripple of 5 kN (removed: gain 1e-8). 10 s at 1e-4 s, whole periods.
    let (n, dt, p0, dp) = (100_000, 1e-4, 80e3, 30e3);
    let force: Vec<f64> = sine(n, dt, dp, 2.0, 0.0)
        .iter()
        .zip(sine(n, dt, 5e3, 200.0, 0.3))
        .map(|(a, b)| p0 + a + b)
        .collect();
    let c = (0.0015 * PI).cos();
    for range in [0..n, 20_000..80_000] {
        let s = wheel_force_stats(&force, dt, p0, range.clone()).unwrap();
        // Percentiles of the sampled, filtered sine against the continuous quantiles: measured
        // within 0.05 N; 0.2 N required. Extremes: measured within 0.4 N (the filter's end
        // handling, over the whole record); 2 N required.
        assert!(
            (s.q_low_n - (p0 - dp * c)).abs() < 0.2,
            "{range:?}: {}",
            s.q_low_n
        );
        assert!(
            (s.q_high_n - (p0 + dp * c)).abs() < 0.2,
            "{range:?}: {}",
            s.q_high_n
        );
        assert!((s.reduction_rate - dp * c / p0).abs() < 0.2 / p0);
        assert!((s.q_min_n - (p0 - dp)).abs() < 2.0 && (s.q_max_n - (p0 + dp)).abs() < 2.0);
    }
    // Unfiltered, the ripple would add ≈ 5 kN to the reduction: the filter is applied.
    let s = wheel_force_stats(&force, dt, p0, 0..n).unwrap();
    assert!(s.reduction_rate < (dp + 1e3) / p0);
    assert_eq!(WHEEL_FORCE_LOWPASS_HZ, 20.0);
}

#[test]
fn percentile_peak_of_a_sine() {
    let x = sine(100_000, 1e-3, 1.7, 1.0, 0.0);
    // Whole periods: max(|Q_0.15|, |Q_99.85|) = 1.7 cos(0.0015 π), up to the sampling of the
    // sine (1000 samples a period): measured 1.5e-5; 1e-4 required.
    assert!((percentile_peak(&x).unwrap() - 1.7 * (0.0015 * PI).cos()).abs() < 1e-4);
}

#[test]
fn an_unknown_limit_set_lists_the_known_ones() {
    match limit_set("uic_518").unwrap_err() {
        ModelError::UnknownPreset { kind, name, known } => {
            assert_eq!((kind, name.as_str()), ("limit set", "uic_518"));
            assert_eq!(known, vec!["gb_t_5599", "en_14363", "fra_49cfr213"]);
        }
        other => panic!("{other:?}"),
    }
    let msg = limit_set("x").unwrap_err().to_string();
    assert!(
        msg.contains("gb_t_5599") && msg.contains("en_14363") && msg.contains("fra_49cfr213"),
        "{msg}"
    );
}

#[test]
fn every_limit_carries_its_source_and_status() {
    for set in &LIMIT_SETS {
        assert!(!set.limits.is_empty());
        for l in set.limits {
            assert!(!l.provenance.source.is_empty() && !l.provenance.note.is_empty());
            // Only the FRA text was read; the rest is secondary.
            assert_eq!(
                l.provenance.confirmed,
                set.name == "fra_49cfr213",
                "{} {:?}",
                set.name,
                l.criterion
            );
        }
    }
}

#[test]
fn checks_give_pass_fail_value_and_limit() {
    let gb = limit_set("gb_t_5599").unwrap();
    let m = RunningMeasures {
        wheel_load_reduction_rate: Some(0.65),
        car_body_vertical_acceleration_m_s2: Some(1.0),
        sperling_vertical: Some(3.0),
        ..Default::default()
    };
    let r = check(gb, &m).unwrap();
    let got: Vec<_> = r
        .iter()
        .map(|c| (c.criterion, c.value, c.limit, c.verdict))
        .collect();
    assert_eq!(
        got,
        vec![
            (
                Criterion::WheelLoadReductionRate,
                Some(0.65),
                Some(0.6),
                Verdict::Fail
            ),
            (
                Criterion::CarBodyVerticalAcceleration,
                Some(1.0),
                Some(2.5),
                Verdict::Pass
            ),
            // Pass requires W < 3.0.
            (Criterion::SperlingVertical, Some(3.0), Some(3.0), Verdict::Fail),
        ]
    );
    let r = check(gb, &RunningMeasures::default()).unwrap();
    assert!(r
        .iter()
        .all(|c| c.verdict == Verdict::NotEvaluated && c.value.is_none()));

    // EN 14363: Q ≤ 90 kN + P0, resolved with the static load; without it, not evaluated.
    let en = limit_set("en_14363").unwrap();
    let q = |q: f64, p0: Option<f64>| {
        check(
            en,
            &RunningMeasures {
                max_vertical_wheel_force_n: Some(q),
                static_wheel_load_n: p0,
                ..Default::default()
            },
        )
        .unwrap()[0]
    };
    assert_eq!(
        (q(170e3, Some(80e3)).verdict, q(170e3, Some(80e3)).limit),
        (Verdict::Pass, Some(170e3))
    );
    assert_eq!(q(170.001e3, Some(80e3)).verdict, Verdict::Fail);
    assert_eq!(q(100e3, None).verdict, Verdict::NotEvaluated);

    // FRA: no wheel below 60 % of static, i.e. a reduction rate ≤ 0.4.
    let fra = limit_set("fra_49cfr213").unwrap();
    let rate = |r: f64| {
        check(
            fra,
            &RunningMeasures {
                wheel_load_reduction_rate: Some(r),
                ..Default::default()
            },
        )
        .unwrap()[0]
            .verdict
    };
    assert_eq!((rate(0.4), rate(0.41)), (Verdict::Pass, Verdict::Fail));
}

#[test]
fn bad_safety_inputs_are_refused() {
    let f = vec![80e3; 100];
    assert_field(
        wheel_force_stats(&f, 1e-4, 0.0, 0..100).unwrap_err(),
        "static_load_n",
        "0",
        "> 0",
    );
    assert_field(
        wheel_force_stats(&f, 1e-4, 80e3, 50..50).unwrap_err(),
        "evaluate",
        "50..50",
        "0..100",
    );
    assert_field(
        wheel_force_stats(&f, 1e-4, 80e3, 0..101).unwrap_err(),
        "evaluate",
        "0..101",
        "0..100",
    );
    assert_field(
        percentile(&f, 100.5).unwrap_err(),
        "percentile[0]",
        "100.5",
        "[0, 100]",
    );
    assert_field(percentile(&[], 50.0).unwrap_err(), "values.len", "0", ">= 1");
    let nan = RunningMeasures {
        sperling_vertical: Some(f64::NAN),
        ..Default::default()
    };
    let gb = limit_set("gb_t_5599").unwrap();
    assert_field(
        check(gb, &nan).unwrap_err(),
        "measures.sperling_vertical",
        "NaN",
        "finite",
    );
    let p0 = RunningMeasures {
        static_wheel_load_n: Some(-1.0),
        ..Default::default()
    };
    assert_field(
        check(gb, &p0).unwrap_err(),
        "measures.static_wheel_load_n",
        "-1",
        "> 0 N",
    );
}
