//! One-third-octave bands and the resolution rules (docs/vibration.md §2, §4): exact centres
//! and edges against IEC 61260-1, nominal labels against the ISO 266 list written out here,
//! and the lowest/highest resolved bands against the defining inequalities.

use crate::support;

use railsweep_model::vibration::*;
use support::assert_field;

/// ISO 266 nominal one-third-octave mid-band frequencies, 1 Hz to 20 kHz, written out.
const ISO_266_1HZ_TO_20KHZ: [f64; 44] = [
    1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0,
    80.0, 100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0, 1250.0, 1600.0,
    2000.0, 2500.0, 3150.0, 4000.0, 5000.0, 6300.0, 8000.0, 10000.0, 12500.0, 16000.0, 20000.0,
];

#[test]
fn centres_and_edges_are_the_base_10_exact_values() {
    for k in Band::MIN_INDEX..=Band::MAX_INDEX {
        let b = Band::new(k).unwrap();
        let fm = 1000.0 * 10f64.powf(k as f64 / 10.0);
        // Same closed form evaluated here: agreement to rounding (1e-14 relative).
        assert!((b.centre_hz() / fm - 1.0).abs() < 1e-14);
        assert!((b.lower_hz() / (fm * 10f64.powf(-0.05)) - 1.0).abs() < 1e-14);
        assert!((b.upper_hz() / (fm * 10f64.powf(0.05)) - 1.0).abs() < 1e-14);
        // Geometric centre, one tenth of a decade wide, edges shared with the neighbours.
        assert!(((b.lower_hz() * b.upper_hz()).sqrt() / fm - 1.0).abs() < 1e-14);
        assert!((b.width_hz() / fm - (10f64.powf(0.05) - 10f64.powf(-0.05))).abs() < 1e-14);
        if let Some(next) = b.next() {
            assert!((next.lower_hz() / b.upper_hz() - 1.0).abs() < 1e-14);
        }
    }
    assert_eq!(Band::new(0).unwrap().centre_hz(), 1000.0);
    assert!((Band::new(-30).unwrap().centre_hz() - 1.0).abs() < 1e-15);
}

#[test]
fn nominal_labels_follow_iso_266_from_1_hz_to_20_khz() {
    let got: Vec<f64> = (-30..=13).map(|k| Band::new(k).unwrap().nominal_hz()).collect();
    assert_eq!(got, ISO_266_1HZ_TO_20KHZ);
    for (k, &nominal) in (-30..=13).zip(&ISO_266_1HZ_TO_20KHZ) {
        let b = Band::from_nominal_hz(nominal).unwrap();
        assert_eq!(b.index(), k);
        // Nominal within 1 % of exact (largest: 1.6 vs 1.585, 0.95 %).
        assert!((nominal / b.centre_hz() - 1.0).abs() < 0.01, "{nominal}");
    }
    assert_eq!(Band::from_nominal_hz(31.5).unwrap().to_string(), "31.5 Hz");
    assert_eq!(Band::from_nominal_hz(0.315).unwrap().index(), -35);
    assert_eq!(Band::from_nominal_hz(100_000.0).unwrap().index(), Band::MAX_INDEX);
}

#[test]
fn unknown_nominal_frequencies_and_indices_are_refused() {
    assert_field(
        Band::from_nominal_hz(30.0).unwrap_err(),
        "band.nominal_hz",
        "30",
        "ISO 266 nominal",
    );
    assert_field(
        Band::from_nominal_hz(-1.0).unwrap_err(),
        "band.nominal_hz",
        "-1",
        "ISO 266 nominal",
    );
    assert_field(Band::new(21).unwrap_err(), "band.index", "21", "[-40, 20]");
}

#[test]
fn lowest_band_spans_four_bins_of_the_record() {
    // Record lengths of the evaluation window (30 m at 300 and 200 km/h) and of car-body runs.
    for (t, nominal) in [(0.36, 50.0), (0.54, 40.0), (1.0, 20.0), (5.0, 4.0), (20.0, 1.0)] {
        let b = lowest_resolved_band(t).unwrap();
        assert_eq!(b.nominal_hz(), nominal, "T = {t} s");
        assert!(b.width_hz() * t >= MIN_BINS_PER_BAND);
        let below = Band::new(b.index() - 1).unwrap();
        assert!(below.width_hz() * t < MIN_BINS_PER_BAND);
    }
}

#[test]
fn highest_band_has_ten_samples_a_period_at_its_upper_edge() {
    for (dt, nominal) in [(1e-4, 800.0), (8e-6, 10000.0), (1e-3, 80.0), (2.5e-4, 315.0)] {
        let b = highest_resolved_band(dt).unwrap();
        assert_eq!(b.nominal_hz(), nominal, "dt = {dt} s");
        assert!(b.upper_hz() * MIN_SAMPLES_PER_PERIOD * dt <= 1.0);
        assert!(b.next().unwrap().upper_hz() * MIN_SAMPLES_PER_PERIOD * dt > 1.0);
    }
}

#[test]
fn resolved_bands_of_the_default_window() {
    // 0.36 s at 1e-4 s: 50 Hz to 800 Hz, 13 bands; at 8e-6 s: 50 Hz to 10 kHz.
    let bands = resolved_bands(3600, 1e-4).unwrap();
    assert_eq!(bands.len(), 13);
    assert_eq!((bands[0].nominal_hz(), bands[12].nominal_hz()), (50.0, 800.0));
    let fine = resolved_bands(45_000, 8e-6).unwrap();
    assert_eq!(
        (fine[0].nominal_hz(), fine[fine.len() - 1].nominal_hz()),
        (50.0, 10000.0)
    );
}

#[test]
fn a_record_too_short_for_its_bands_is_refused() {
    // 10 samples at 1e-4 s = 1 ms: the lowest resolvable band (20 kHz) is above the highest (800 Hz).
    assert_field(
        resolved_bands(10, 1e-4).unwrap_err(),
        "duration_s",
        "0.001",
        ">= 0.0218",
    );
    assert_field(lowest_resolved_band(0.0).unwrap_err(), "duration_s", "0", "> 0");
    assert_field(highest_resolved_band(f64::NAN).unwrap_err(), "dt_s", "NaN", "> 0");
}
