//! ISO 2631-1 Wk and `a_w`, and the comfort scale (docs/vibration.md §7).
//!
//! Wk is checked against (1) its defining formula, evaluated here in real arithmetic factor by
//! factor, and (2) ISO 2631-1:1997 Table 3, Wk × 1000 at the nominal one-third-octave
//! frequencies 0.1–400 Hz. The table values below are from secondary sources: two independent
//! public transcriptions (one of them of GB/T 13441.1-2007, the Chinese identical adoption)
//! that agree with each other to every digit; they were not read in the standard itself.

use crate::support;

use railsweep_model::vibration::*;
use support::{assert_field, sine};

/// ISO 2631-1:1997 Table 3, Wk × 1000 at the nominal frequencies (secondary source, above).
const TABLE_3_WK: [(f64, f64); 37] = [
    (0.1, 31.2),
    (0.125, 48.6),
    (0.16, 79.0),
    (0.2, 121.0),
    (0.25, 182.0),
    (0.315, 263.0),
    (0.4, 352.0),
    (0.5, 418.0),
    (0.63, 459.0),
    (0.8, 477.0),
    (1.0, 482.0),
    (1.25, 484.0),
    (1.6, 494.0),
    (2.0, 531.0),
    (2.5, 631.0),
    (3.15, 804.0),
    (4.0, 967.0),
    (5.0, 1039.0),
    (6.3, 1054.0),
    (8.0, 1036.0),
    (10.0, 988.0),
    (12.5, 902.0),
    (16.0, 768.0),
    (20.0, 636.0),
    (25.0, 513.0),
    (31.5, 405.0),
    (40.0, 314.0),
    (50.0, 246.0),
    (63.0, 186.0),
    (80.0, 132.0),
    (100.0, 88.7),
    (125.0, 54.0),
    (160.0, 28.5),
    (200.0, 15.2),
    (250.0, 7.9),
    (315.0, 3.98),
    (400.0, 1.95),
];

/// |Wk(f)| from the magnitudes of the four factors, real arithmetic:
/// |H_h| = f²/√((f1² − f²)² + (f f1/Q1)²), |H_l| = f2²/√((f2² − f²)² + (f f2/Q2)²),
/// |H_t| = √(1 + (f/f3)²)/√((1 − (f/f4)²)² + (f/(Q4 f4))²),
/// |H_s| = (f5/f6)² √((1 − (f/f5)²)² + (f/(Q5 f5))²)/√((1 − (f/f6)²)² + (f/(Q6 f6))²).
fn wk_by_factors(f: f64) -> f64 {
    let q = std::f64::consts::FRAC_1_SQRT_2;
    let (f1, f2, f3, f4, q4, f5, q5, f6, q6): (f64, f64, f64, f64, f64, f64, f64, f64, f64) =
        (0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91);
    let h = f * f / ((f1 * f1 - f * f).powi(2) + (f * f1 / q).powi(2)).sqrt();
    let l = f2 * f2 / ((f2 * f2 - f * f).powi(2) + (f * f2 / q).powi(2)).sqrt();
    let t =
        (1.0 + (f / f3).powi(2)).sqrt() / ((1.0 - (f / f4).powi(2)).powi(2) + (f / (q4 * f4)).powi(2)).sqrt();
    let s = (f5 / f6).powi(2) * ((1.0 - (f / f5).powi(2)).powi(2) + (f / (q5 * f5)).powi(2)).sqrt()
        / ((1.0 - (f / f6).powi(2)).powi(2) + (f / (q6 * f6)).powi(2)).sqrt();
    h * l * t * s
}

#[test]
fn wk_equals_its_defining_formula() {
    for &(f, _) in &TABLE_3_WK {
        // Complex and real evaluation of the same formula: rounding only (1e-13 relative).
        assert!((WK.factor(f) / wk_by_factors(f) - 1.0).abs() < 1e-13, "{f} Hz");
    }
    assert_eq!(WK.factor(0.0), 0.0);
}

#[test]
fn wk_reproduces_iso_2631_1_table_3() {
    // Table 3 gives three significant figures; the formula at the nominal frequency agrees to
    // at most 0.7 of a unit of the last digit (measured). Required: within one unit. The
    // brief's frequencies 1, 2, 4, 8, 16, 31.5, 63 Hz are among these.
    let mut worst: f64 = 0.0;
    for &(f, tab) in &TABLE_3_WK {
        let unit = 10f64.powf(tab.log10().floor() - 2.0);
        let dev = (1000.0 * WK.factor(f) - tab).abs() / unit;
        assert!(dev <= 1.0, "{f} Hz: {} vs {tab}", 1000.0 * WK.factor(f));
        worst = worst.max(dev);
    }
    assert!(
        worst > 0.5,
        "the table is rounded: some values must differ by half a unit or more"
    );
}

#[test]
fn a_w_of_sines_is_their_weighted_rms() {
    // 8 s at 1e-3 s; frequencies with whole periods in the record, so each is one FFT line.
    let (n, dt) = (8000, 1e-3);
    for (amp, f) in [(0.5, 1.0), (0.2, 5.0), (1.0, 12.5), (0.3, 63.0)] {
        let x = sine(n, dt, amp, f, 0.7);
        let a_w = weighted_rms(&x, dt, &WK).unwrap();
        // Exact: rounding only (1e-12 relative).
        assert!(
            (a_w / (amp / 2f64.sqrt() * WK.factor(f)) - 1.0).abs() < 1e-12,
            "{f} Hz: {a_w}"
        );
    }
    // Two lines add in power; a constant offset is removed (Wk(0) = 0).
    let x: Vec<f64> = sine(n, dt, 0.4, 2.0, 0.0)
        .iter()
        .zip(sine(n, dt, 0.3, 8.0, 1.0))
        .map(|(a, b)| 0.25 + a + b)
        .collect();
    let expected = (0.08 * WK.factor(2.0).powi(2) + 0.045 * WK.factor(8.0).powi(2)).sqrt();
    assert!((weighted_rms(&x, dt, &WK).unwrap() / expected - 1.0).abs() < 1e-12);
}

#[test]
fn comfort_grades_split_the_overlaps_at_their_geometric_means() {
    use ComfortGrade::*;
    let cases = [
        (0.0, NotUncomfortable, None),
        (0.2, NotUncomfortable, None),
        (0.315, ALittleUncomfortable, None),
        (0.4, ALittleUncomfortable, None),
        (0.55, ALittleUncomfortable, Some(FairlyUncomfortable)),
        (
            (0.5f64 * 0.63).sqrt(),
            FairlyUncomfortable,
            Some(ALittleUncomfortable),
        ),
        (0.7, FairlyUncomfortable, None),
        (0.85, FairlyUncomfortable, Some(Uncomfortable)),
        (0.95, Uncomfortable, Some(FairlyUncomfortable)),
        (1.3, Uncomfortable, Some(VeryUncomfortable)),
        (1.5, VeryUncomfortable, Some(Uncomfortable)),
        (1.8, VeryUncomfortable, None),
        (2.1, VeryUncomfortable, Some(ExtremelyUncomfortable)),
        (2.3, ExtremelyUncomfortable, Some(VeryUncomfortable)),
        (3.0, ExtremelyUncomfortable, None),
    ];
    for (a_w, grade, also) in cases {
        let got = comfort_grade(a_w).unwrap();
        assert_eq!((got.grade, got.also), (grade, also), "a_w = {a_w}");
    }
    assert_eq!(
        ComfortGrade::FairlyUncomfortable.description(),
        "fairly uncomfortable"
    );
    // The scale is from a secondary source; the Wk parameters were read in a reproduction.
    const { assert!(!COMFORT_SCALE_PROVENANCE.confirmed && WK.provenance.confirmed) };
}

#[test]
fn bad_comfort_inputs_are_refused() {
    assert_field(comfort_grade(-0.1).unwrap_err(), "a_w_m_s2", "-0.1", ">= 0");
    assert_field(
        comfort_grade(f64::INFINITY).unwrap_err(),
        "a_w_m_s2",
        "inf",
        "finite",
    );
    assert_field(
        weighted_rms(&[0.0; 10], -1e-3, &WK).unwrap_err(),
        "dt_s",
        "-0.001",
        "> 0",
    );
}
