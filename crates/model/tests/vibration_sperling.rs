//! Sperling's ride index (docs/vibration.md §8): the weighting against its formula and an
//! independent evaluation, the index of a sine against its closed form `(A B_v(f))^{0.3}`
//! (A in cm/s²), the classic single-frequency formula as a cross-check, the window-length
//! effect of the line sum, the scales, and bad options.

use crate::support;

use railsweep_model::vibration::*;
use support::{assert_field, sine, uniform_noise};

/// B_v at chosen frequencies, evaluated independently (NumPy, from the formula of
/// docs/vibration.md §8) and printed to 5 decimals.
const B_V: [(f64, f64); 6] = [
    (0.5, 0.33751),
    (1.0, 0.49046),
    (2.0, 0.61174),
    (5.0, 0.81505),
    (10.0, 0.49431),
    (20.0, 0.21454),
];

#[test]
fn the_weighting_equals_its_formula() {
    for (f, bv) in B_V {
        // Printed to 5 decimals: within half a unit of the last (5e-6).
        assert!(
            (sperling_weight_vertical(f) - bv).abs() <= 5e-6,
            "{f} Hz: {}",
            sperling_weight_vertical(f)
        );
        assert!((sperling_weight_horizontal(f) / sperling_weight_vertical(f) - 1.25).abs() < 1e-15);
        let f2 = f * f;
        let bh = 0.737
            * ((1.911 * f2 + (0.25 * f2).powi(2))
                / ((1.0 - 0.277 * f2).powi(2) + (1.563 * f - 0.0368 * f2 * f).powi(2)))
            .sqrt();
        assert!((sperling_weight_horizontal(f) - bh).abs() < 1e-15);
    }
}

#[test]
fn the_index_of_a_sine_is_its_closed_form() {
    // 15 s at 0.01 s, 5 s windows: each window holds whole periods, so the sine is one line.
    let (n, dt) = (1500, 0.01);
    for (amp, f) in [(0.3, 2.0), (0.1, 5.0), (0.5, 1.2), (0.2, 9.8)] {
        let x = sine(n, dt, amp, f, 0.4);
        let wz = sperling_vertical(&x, dt, &SperlingOptions::default()).unwrap();
        assert_eq!(wz.per_window.len(), 3);
        assert_eq!(wz.unused_s, 0.0);
        let exact = (100.0 * amp * sperling_weight_vertical(f)).powf(0.3);
        for w in &wz.per_window {
            // Rounding only (1e-12 relative).
            assert!((w / exact - 1.0).abs() < 1e-12, "{f} Hz: {w} vs {exact}");
        }
        assert!((wz.value() / exact - 1.0).abs() < 1e-12 && (wz.mean() / exact - 1.0).abs() < 1e-12);
    }
    // A record of 17.3 s: three windows, 2.3 s unused.
    let x = sine(1730, dt, 0.3, 2.0, 0.0);
    let wz = sperling_vertical(&x, dt, &SperlingOptions::default()).unwrap();
    assert_eq!(wz.per_window.len(), 3);
    assert!((wz.unused_s - 2.3).abs() < 1e-9);
}

#[test]
fn the_b_form_agrees_with_sperlings_single_frequency_formula() {
    // Sperling's Wz = 0.896 (A³ F(f)/f)^{0.1}, F = 0.325 f² (f < 5.9 Hz), 400/f² (5.9–20 Hz):
    // a different fit of the same curves, not an identity. Measured within 2.4 % over 1–10 Hz;
    // 3 % required.
    let amp_cm = 100.0;
    for i in 0..=90 {
        let f = 1.0 + 0.1 * i as f64;
        let big_f = if f < 5.9 { 0.325 * f * f } else { 400.0 / (f * f) };
        let classic = 0.896 * (amp_cm * amp_cm * amp_cm * big_f / f).powf(0.1);
        let b_form = (amp_cm * sperling_weight_vertical(f)).powf(0.3);
        assert!(
            (b_form / classic - 1.0).abs() < 0.03,
            "{f} Hz: {b_form} vs {classic}"
        );
    }
}

#[test]
fn shorter_windows_raise_the_index_of_broadband_vibration() {
    // White noise of variance σ²: the DFT line X_i of an N-sample window has E|X_i|² = Nσ² and
    // |X_i|² exponential, so E[A_i³] = 8 σ³ N^{-3/2} Γ(5/2) and
    // E[Wz^{10}] = (100)³ 8 σ³ Γ(5/2) N^{-3/2} Σ_i B_v(f_i)³ over the window's lines. The ratio
    // of 1 s to 5 s windows of (mean over windows of Wz^{10})^{1/10} is then
    // (S_1/S_5)^{1/10}, S = N^{-3/2} Σ B_v³: 1.0840 (≈ 5^{1/20}, as Σ A³ ∝ df^{1/2}).
    // (The plain mean of Wz is lower for short windows by the scatter of each window's sum.)
    let (n, dt) = (600_000, 0.005);
    let lines = |window_s: f64| {
        let nw = (window_s / dt).round() as usize;
        let df = 1.0 / window_s;
        let sum: f64 = (1..=nw / 2)
            .map(|k| k as f64 * df)
            .filter(|f| (0.5..=40.0).contains(f))
            .map(|f| sperling_weight_vertical(f).powi(3))
            .sum();
        sum * (nw as f64).powf(-1.5)
    };
    let expected = (lines(1.0) / lines(5.0)).powf(0.1);
    assert!((expected - 1.0840).abs() < 1e-4 && (expected - 5f64.powf(0.05)).abs() < 1e-3);
    let x = uniform_noise(n, 0.2, 7);
    let power_mean = |window_s| {
        let opts = SperlingOptions {
            window_s,
            ..Default::default()
        };
        let w = sperling_vertical(&x, dt, &opts).unwrap().per_window;
        (w.iter().map(|v| v.powi(10)).sum::<f64>() / w.len() as f64).powf(0.1)
    };
    let ratio = power_mean(1.0) / power_mean(5.0);
    // Measured over seeds 7–12: within 0.05 % of the expectation; 0.3 % required.
    assert!(
        (ratio / expected - 1.0).abs() < 0.003,
        "ratio {ratio} vs {expected}"
    );
}

#[test]
fn the_scales_give_words_and_grades() {
    assert!(sperling_description(0.5).is_none());
    assert_eq!(sperling_description(1.0).unwrap().wz, 1.0);
    assert_eq!(
        sperling_description(2.7).unwrap().description,
        "more pronounced but not unpleasant"
    );
    assert_eq!(sperling_description(4.2).unwrap().wz, 4.0);
    use RideQualityGrade::*;
    for (wz, g) in [
        (2.0, Excellent),
        (2.5, Good),
        (2.74, Good),
        (2.75, Pass),
        (2.99, Pass),
        (3.0, Fail),
    ] {
        assert_eq!(gb_t_5599_ride_grade(wz), g, "{wz}");
    }
    for p in [
        SPERLING_WEIGHTING_PROVENANCE,
        SPERLING_SCALE_PROVENANCE,
        GB_T_5599_RIDE_GRADE_PROVENANCE,
    ] {
        assert!(!p.confirmed && !p.source.is_empty());
    }
}

#[test]
fn bad_options_are_refused() {
    let x = vec![0.0; 300];
    let long = SperlingOptions::default(); // 5 s > 3 s of record
    assert_field(
        sperling_vertical(&x, 0.01, &long).unwrap_err(),
        "sperling.window_s",
        "5",
        "<= 3 s",
    );
    let band = SperlingOptions {
        window_s: 1.0,
        band_hz: [0.5, 80.0],
    };
    assert_field(
        sperling_vertical(&x, 0.01, &band).unwrap_err(),
        "sperling.band_hz",
        "[0.5, 80]",
        "50 Hz",
    );
    let zero = SperlingOptions {
        window_s: 0.0,
        ..Default::default()
    };
    assert_field(
        sperling_vertical(&x, 0.01, &zero).unwrap_err(),
        "sperling.window_s",
        "0",
        "> 0",
    );
}
