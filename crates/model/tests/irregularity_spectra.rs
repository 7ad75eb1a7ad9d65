//! Spectra, band variances and specs (docs/model.md §5): the formulas of docs/model.md §5 typed in
//! again here, the RMS figures, an independent quadrature, labels, serde shapes and errors.

use crate::support;

use std::f64::consts::TAU;

use railsweep_model::irregularity::*;
use railsweep_model::ModelError;
use support::variance_by_simpson;

fn spec(s: Spectrum, lo: f64, hi: f64) -> IrregularitySpec {
    IrregularitySpec::single(s, lo, hi).unwrap()
}

fn err_text(e: ModelError) -> String {
    e.to_string()
}

/// docs/model.md §5 typed in again, in the units docs/model.md gives them.
fn model_md_psd_omega(name: &str, omega: f64) -> f64 {
    let o2 = omega * omega;
    let german = |a: f64| a * 0.8246f64.powi(2) / ((o2 + 0.0206f64.powi(2)) * (o2 + 0.8246f64.powi(2)));
    let fra = |a_cm2: f64| 0.25 * a_cm2 * 1e-4 * 0.8245f64.powi(2) / (o2 * (o2 + 0.8245f64.powi(2)));
    match name {
        "german_low" => german(4.032e-7),
        "german_high" => german(1.080e-6),
        "fra1" => fra(1.2107),
        "fra2" => fra(1.0181),
        "fra3" => fra(0.6816),
        "fra4" => fra(0.5376),
        "fra5" => fra(0.2095),
        "fra6" => fra(0.0339),
        "china_hsr" => {
            let n = omega / TAU;
            let (a, k) = if n <= 0.0187 {
                (1.0544e-5, 3.3891)
            } else if n <= 0.0474 {
                (3.5588e-3, 1.9271)
            } else if n <= 0.1533 {
                (1.9784e-2, 1.3643)
            } else {
                (3.9488e-4, 3.4516)
            };
            // mm²/(1/m) → m²/(1/m), then S_Ω = S_n/2π.
            a / n.powf(k) * 1e-6 / TAU
        }
        "sato" => 4.15e-8 / (o2 * omega),
        _ => unreachable!(),
    }
}

#[test]
fn psd_formulas_match_model_md() {
    // Both sides evaluate the same closed form in f64 with different operation orders: a few
    // ulps apart, so 1e-12 relative is generous yet catches any wrong constant or unit factor.
    for name in [
        "german_low",
        "german_high",
        "fra1",
        "fra2",
        "fra3",
        "fra4",
        "fra5",
        "fra6",
        "china_hsr",
        "sato",
    ] {
        let s = Spectrum::from_name(name).unwrap();
        assert_eq!(s.name(), name);
        for i in 0..=200 {
            let omega = TAU * 10f64.powf(-2.5 + 5.0 * i as f64 / 200.0); // n from 0.003 to 300 1/m
            let want = model_md_psd_omega(name, omega);
            let got = s.psd_omega(omega);
            assert!(
                (got / want - 1.0).abs() < 1e-12,
                "{name} at Ω = {omega}: {got} vs {want}"
            );
            // S_n(n) = 2π S_Ω(2πn), same tolerance.
            let n = omega / TAU;
            assert!(
                (s.psd_n(n) / (TAU * want) - 1.0).abs() < 1e-12,
                "{name} S_n at n = {n}"
            );
        }
    }
}

#[test]
fn rms_figures_of_model_md() {
    // docs/model.md §5 states the RMS to 2 decimals (German, TB/T) or 1 decimal (FRA) in mm: the
    // computed value must round to the stated one, i.e. lie within half a unit of its last digit.
    let cases: Vec<(IrregularitySpec, f64, f64)> = vec![
        (spec(Spectrum::GermanLow, 1.0, 50.0), 1.58, 0.005),
        (spec(Spectrum::GermanHigh, 1.0, 50.0), 2.58, 0.005),
        (spec(Spectrum::Fra(FraClass::Class1), 1.0, 50.0), 13.7, 0.05),
        (spec(Spectrum::Fra(FraClass::Class2), 1.0, 50.0), 12.6, 0.05),
        (spec(Spectrum::Fra(FraClass::Class3), 1.0, 50.0), 10.3, 0.05),
        (spec(Spectrum::Fra(FraClass::Class4), 1.0, 50.0), 9.2, 0.05),
        (spec(Spectrum::Fra(FraClass::Class5), 1.0, 50.0), 5.7, 0.05),
        (spec(Spectrum::Fra(FraClass::Class6), 1.0, 50.0), 2.3, 0.05),
        (spec(Spectrum::ChinaHsr, 2.0, 200.0), 1.22, 0.005),
    ];
    println!("{:<28} {:>12} {:>10}", "band", "RMS (mm)", "docs");
    for (s, stated, half_unit) in &cases {
        let rms_mm = s.rms_m() * 1e3;
        println!("{:<28} {:>12.5} {:>10}", s.label(), rms_mm, stated);
        assert!(
            (rms_mm - stated).abs() <= *half_unit,
            "{}: {rms_mm} mm vs docs/model.md {stated} mm",
            s.label()
        );
    }
    let composite = IrregularitySpec::paper_0_01_50m();
    println!("{:<28} {:>12.5}", composite.label(), composite.rms_m() * 1e3);
    let sato = spec(Spectrum::Sato { a: 4.15e-8 }, 0.01, 1.0);
    // Closed form: ∫ A/Ω³ dΩ = A/2 (Ω_lo⁻² − Ω_hi⁻²).
    let exact = 4.15e-8 / 2.0 * ((TAU / 1.0f64).powi(-2) - (TAU / 0.01f64).powi(-2));
    println!(
        "{:<28} {:>12.5} (closed form {:.5})",
        sato.label(),
        sato.rms_m() * 1e3,
        exact.sqrt() * 1e3
    );
    // Adaptive Simpson at rel_tol 1e-11 on a power law: 1e-9 relative is loose.
    assert!((sato.variance_m2() / exact - 1.0).abs() < 1e-9);
}

#[test]
fn band_variance_against_independent_quadrature() {
    // Composite Simpson with 20 000 log panels per smooth piece: its error is ~h⁴ f⁗/180 with
    // h = ln(Ω_hi/Ω_lo)/20 000 ≤ 2.3e-4, i.e. < 1e-13 relative for these rational/power-law
    // integrands; the library's tolerance is 1e-11. 1e-9 leaves two decades of margin.
    let mut specs = vec![
        spec(Spectrum::GermanLow, 1.0, 50.0),
        spec(Spectrum::GermanHigh, 1.0, 50.0),
        spec(Spectrum::ChinaHsr, 2.0, 200.0),
        spec(Spectrum::ChinaHsr, 3.0, 40.0),
        spec(Spectrum::Sato { a: 5.0e-7 }, 0.01, 1.0),
        IrregularitySpec::paper_0_01_50m(),
    ];
    for c in FraClass::ALL {
        specs.push(spec(Spectrum::Fra(c), 1.0, 50.0));
    }
    for s in &specs {
        let lib = s.variance_m2();
        let ind = variance_by_simpson(s);
        println!(
            "{:<45} library {lib:.12e}  test {ind:.12e}  ratio-1 {:.2e}",
            s.label(),
            lib / ind - 1.0
        );
        assert!((lib / ind - 1.0).abs() < 1e-9, "{}", s.label());
    }
}

#[test]
fn china_pieces_meet_at_breaks() {
    // docs/model.md §5: the TB/T pieces meet within 0.4 %. Evaluate just left and right of each break:
    // the offset 1e-9 changes S by k·1e-9 ≈ 3.5e-9 relative, negligible against 4e-3.
    let s = Spectrum::ChinaHsr;
    for n in [0.0187, 0.0474, 0.1533] {
        let left = s.psd_n(n * (1.0 - 1e-9));
        let right = s.psd_n(n * (1.0 + 1e-9));
        let jump = right / left - 1.0;
        println!("break n = {n}: S_right/S_left - 1 = {:+.4} %", jump * 100.0);
        assert!(jump.abs() < 0.004, "break at n = {n}: {jump}");
    }
}

#[test]
fn tabulated_is_log_log_interpolation() {
    // Points on S_n = C n^-3: log–log interpolation reproduces a power law to rounding (1e-12).
    let c = 2.0e-9;
    let n: Vec<f64> = vec![0.01, 0.03, 0.1, 0.4, 1.0];
    let s: Vec<f64> = n.iter().map(|v| c * v.powi(-3)).collect();
    let t = TabulatedPsd::from_points("test", Abscissa::NPerM, n.clone(), s.clone()).unwrap();
    for i in 0..=100 {
        let v = 0.01 * 100f64.powf(i as f64 / 100.0);
        assert!((t.psd_n_m3(v) / (c * v.powi(-3)) - 1.0).abs() < 1e-12, "n = {v}");
    }
    assert_eq!(t.validity_wavelength_m(), (1.0, 100.0));
    // The same table by wavelength (increasing λ) is the same spectrum.
    let lam: Vec<f64> = n.iter().rev().map(|v| 1.0 / v).collect();
    let s_rev: Vec<f64> = s.iter().rev().copied().collect();
    let tl = TabulatedPsd::from_points("test", Abscissa::WavelengthM, lam, s_rev).unwrap();
    for v in [0.012, 0.2, 0.77] {
        assert!((tl.psd_n_m3(v) / t.psd_n_m3(v) - 1.0).abs() < 1e-12);
    }
    // Band variance against the closed form ∫ C n^-3 dn = C/2 (n_lo⁻² − n_hi⁻²) (S_n dn = S_Ω dΩ).
    let part = IrregularitySpec::single(Spectrum::Tabulated(t.clone()), 2.0, 50.0).unwrap();
    let exact = c / 2.0 * (0.02f64.powi(-2) - 0.5f64.powi(-2));
    assert!(
        (part.variance_m2() / exact - 1.0).abs() < 1e-9,
        "{} vs {exact}",
        part.variance_m2()
    );
    // From CSV text, columns in any order with an extra one.
    let csv = "# a PSD\nnote,psd_m3,n_per_m\na,2e-3,0.01\nb,7.4074074074074075e-5,0.03\n\nc,2e-6,0.1\n";
    let tc = TabulatedPsd::from_csv("psd.csv", csv).unwrap();
    assert_eq!(tc.len(), 3);
    assert!((tc.psd_n_m3(0.05) / (c * 0.05f64.powi(-3)) - 1.0).abs() < 1e-12);
}

#[test]
fn labels_are_canonical() {
    assert_eq!(IrregularitySpec::paper_1_50m().label(), "german_low[1-50m]");
    assert_eq!(
        IrregularitySpec::paper_0_01_50m().label(),
        "german_low[1-50m]+sato(a=4.15e-8)[0.01-1m]"
    );
    assert_eq!(
        spec(Spectrum::Fra(FraClass::Class6), 1.0, 50.0).label(),
        "fra6[1-50m]"
    );
    assert_eq!(spec(Spectrum::ChinaHsr, 2.0, 200.0).label(), "china_hsr[2-200m]");
    assert_eq!(
        spec(Spectrum::GermanHigh, 1.5, 80.0).label(),
        "german_high[1.5-80m]"
    );
    let t = |s2: f64| {
        TabulatedPsd::from_points("t", Abscissa::NPerM, vec![0.01, 0.1, 1.0], vec![1e-3, 1e-5, s2]).unwrap()
    };
    let l1 = Spectrum::Tabulated(t(1e-8)).label();
    assert!(l1.starts_with("tabulated(pts=3,fnv1a="), "{l1}");
    assert_eq!(l1, Spectrum::Tabulated(t(1e-8)).label(), "stable");
    assert_ne!(
        l1,
        Spectrum::Tabulated(t(1.1e-8)).label(),
        "changes with the data"
    );
    // The label survives a serde round trip.
    let s = IrregularitySpec::paper_0_01_50m();
    let back: IrregularitySpec = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(back.label(), s.label());
}

#[test]
fn serde_shapes() {
    let one: IrregularitySpec =
        serde_json::from_str(r#"{"spectrum": "german_low", "band_m": [1.0, 50.0]}"#).unwrap();
    assert_eq!(one, IrregularitySpec::paper_1_50m());
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        r#"{"spectrum":"german_low","band_m":[1.0,50.0]}"#
    );

    let sato: IrregularitySpec =
        serde_json::from_str(r#"{"spectrum": "sato", "a": 5e-7, "band_m": [0.01, 1.0]}"#).unwrap();
    assert_eq!(sato.parts()[0].spectrum(), &Spectrum::Sato { a: 5e-7 });
    let sato_default: IrregularitySpec =
        serde_json::from_str(r#"{"spectrum": "sato", "band_m": [0.01, 1.0]}"#).unwrap();
    assert_eq!(sato_default.parts()[0].spectrum(), &Spectrum::Sato { a: 4.15e-8 });

    let tab: IrregularitySpec = serde_json::from_str(
        r#"{"spectrum": "tabulated", "n_per_m": [0.005, 0.05, 0.5], "psd_m3": [1e-3, 1e-5, 1e-8], "band_m": [2.0, 200.0]}"#,
    )
    .unwrap();
    assert!(matches!(tab.parts()[0].spectrum(), Spectrum::Tabulated(_)));
    let tab_l: IrregularitySpec = serde_json::from_str(
        r#"{"spectrum": "tabulated", "wavelength_m": [2.0, 20.0, 200.0], "psd_m3": [1e-8, 1e-5, 1e-3], "band_m": [2.0, 200.0]}"#,
    )
    .unwrap();
    assert!((tab_l.variance_m2() / tab.variance_m2() - 1.0).abs() < 1e-12);

    let comp: IrregularitySpec = serde_json::from_str(
        r#"{"parts": [{"spectrum": "german_low", "band_m": [1.0, 50.0]},
                      {"spectrum": "sato", "a": 4.15e-8, "band_m": [0.01, 1.0]}]}"#,
    )
    .unwrap();
    assert_eq!(comp, IrregularitySpec::paper_0_01_50m());
    for s in [one, sato, tab, tab_l, comp] {
        let text = serde_json::to_string(&s).unwrap();
        let back: IrregularitySpec = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s, "round trip of {text}");
    }
}

#[test]
fn unknown_spectrum_lists_known_ones() {
    let e =
        serde_json::from_str::<IrregularitySpec>(r#"{"spectrum": "german_medium", "band_m": [1.0, 50.0]}"#)
            .unwrap_err()
            .to_string();
    assert!(e.contains("spectrum") && e.contains("`german_medium`"), "{e}");
    for known in SPECTRUM_NAMES {
        assert!(e.contains(known), "{e} lacks {known}");
    }
    let e = err_text(Spectrum::from_name("fra7").unwrap_err());
    assert!(
        e.contains("fra7") && e.contains("fra6") && e.contains("china_hsr"),
        "{e}"
    );
    // In a composite the field names the part.
    let e = serde_json::from_str::<IrregularitySpec>(
        r#"{"parts": [{"spectrum": "german_low", "band_m": [1.0, 50.0]}, {"spectrum": "sat", "band_m": [0.01, 1.0]}]}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("parts[1].spectrum") && e.contains("`sat`") && e.contains("sato"),
        "{e}"
    );
}

#[test]
fn band_errors_name_field_value_and_allowed() {
    let e = err_text(IrregularitySpec::single(Spectrum::GermanLow, 50.0, 1.0).unwrap_err());
    assert!(
        e.contains("band_m") && e.contains("[50, 1]") && e.contains("λ_min < λ_max"),
        "{e}"
    );
    let e = err_text(IrregularitySpec::single(Spectrum::GermanLow, 5.0, 5.0).unwrap_err());
    assert!(e.contains("[5, 5]") && e.contains("λ_min < λ_max"), "{e}");
    let e = err_text(IrregularitySpec::single(Spectrum::GermanLow, -1.0, 50.0).unwrap_err());
    assert!(e.contains("[-1, 50]") && e.contains("> 0"), "{e}");
    let e = err_text(IrregularitySpec::single(Spectrum::GermanLow, 1.0, f64::INFINITY).unwrap_err());
    assert!(e.contains("[1, inf]") && e.contains("finite"), "{e}");
    let e = err_text(IrregularitySpec::single(Spectrum::GermanLow, 0.5, 50.0).unwrap_err());
    assert!(
        e.contains("[0.5, 50]") && e.contains("german_low") && e.contains("[1, 300] m"),
        "{e}"
    );
    let e = err_text(IrregularitySpec::single(Spectrum::ChinaHsr, 1.0, 250.0).unwrap_err());
    assert!(
        e.contains("[1, 250]") && e.contains("china_hsr") && e.contains("[2, 200] m"),
        "{e}"
    );
    let e = err_text(IrregularitySpec::single(Spectrum::Sato { a: 4.15e-8 }, 0.01, 2.0).unwrap_err());
    assert!(e.contains("[0.01, 1] m"), "{e}");
    let e = err_text(IrregularitySpec::single(Spectrum::Sato { a: -1.0 }, 0.01, 1.0).unwrap_err());
    assert!(e.contains("a = -1") && e.contains("> 0"), "{e}");
    // A tabulated band must lie within its points.
    let t = TabulatedPsd::from_points("t", Abscissa::NPerM, vec![0.01, 0.1, 1.0], vec![1e-3, 1e-5, 1e-8])
        .unwrap();
    let e = err_text(IrregularitySpec::single(Spectrum::Tabulated(t), 0.5, 50.0).unwrap_err());
    assert!(
        e.contains("[0.5, 50]") && e.contains("tabulated") && e.contains("[1, 100] m"),
        "{e}"
    );
    // Overlapping parts, and all problems at once with the part named.
    let e = serde_json::from_str::<IrregularitySpec>(
        r#"{"parts": [{"spectrum": "german_low", "band_m": [1.0, 50.0]}, {"spectrum": "sato", "band_m": [0.01, 1.5]}]}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("parts[1].band_m") && e.contains("[0.01, 1.5]") && e.contains("[0.01, 1] m"),
        "{e}"
    );
    let parts = vec![
        IrregularityPart::new(Spectrum::GermanLow, 1.0, 50.0).unwrap(),
        IrregularityPart::new(Spectrum::GermanHigh, 20.0, 80.0).unwrap(),
    ];
    let e = err_text(IrregularitySpec::new(parts).unwrap_err());
    assert!(
        e.contains("parts[1].band_m") && e.contains("disjoint from parts[0].band_m = [1, 50]"),
        "{e}"
    );
    let e = serde_json::from_str::<IrregularitySpec>(
        r#"{"parts": [{"spectrum": "german_low", "band_m": [50.0, 1.0]}, {"spectrum": "sato", "a": 0.0, "band_m": [0.01, 1.0]}]}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("parts[0].band_m = [50, 1]") && e.contains("parts[1].a = 0"),
        "both problems at once: {e}"
    );
    // Fields that belong to another spectrum, unknown fields, missing band.
    let e = serde_json::from_str::<IrregularitySpec>(
        r#"{"spectrum": "german_low", "a": 1e-8, "band_m": [1.0, 50.0]}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("a = (given)") && e.contains("only with spectrum `sato`"),
        "{e}"
    );
    let e = serde_json::from_str::<IrregularitySpec>(r#"{"spectrum": "german_low", "band": [1.0, 50.0]}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `band`"), "{e}");
    let e = serde_json::from_str::<IrregularitySpec>(r#"{"spectrum": "german_low"}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("band_m = (missing)"), "{e}");
}

#[test]
fn tabulated_errors_name_the_point_or_line() {
    let e = err_text(
        TabulatedPsd::from_points("t", Abscissa::NPerM, vec![0.01, 0.1, 1.0], vec![1e-3, -1.0, 0.0])
            .unwrap_err(),
    );
    assert!(
        e.contains("t point 2, psd_m3 = -1") && e.contains("t point 3, psd_m3 = 0") && e.contains("> 0"),
        "{e}"
    );
    let e = err_text(
        TabulatedPsd::from_points("t", Abscissa::NPerM, vec![0.01, 0.2, 0.1], vec![1e-3, 1e-4, 1e-5])
            .unwrap_err(),
    );
    assert!(
        e.contains("t point 3, n_per_m = 0.1") && e.contains("strictly increasing"),
        "{e}"
    );
    let e = err_text(
        TabulatedPsd::from_points("t", Abscissa::WavelengthM, vec![1.0, f64::NAN], vec![1e-3, 1e-4])
            .unwrap_err(),
    );
    assert!(e.contains("wavelength_m = NaN") && e.contains("finite"), "{e}");
    // In a spec, the field path of the array element.
    let e = serde_json::from_str::<IrregularitySpec>(
        r#"{"spectrum": "tabulated", "n_per_m": [0.005, 0.5, 0.05], "psd_m3": [1e-3, 1e-5, -1e-8], "band_m": [2.0, 200.0]}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("n_per_m[2] = 0.05") && e.contains("psd_m3[2] = -0.00000001"),
        "{e}"
    );
    // CSV: the line number (line 1 is the header, line 2 a comment).
    let e = err_text(
        TabulatedPsd::from_csv("psd.csv", "n_per_m,psd_m3\n# c\n0.01,1e-3\n0.1,x\n0.05,1e-5\n").unwrap_err(),
    );
    assert!(
        e.contains("psd.csv line 4, column psd_m3 = `x`") && e.contains("a number"),
        "{e}"
    );
    let e = err_text(
        TabulatedPsd::from_csv("psd.csv", "n_per_m,psd_m3\n0.01,1e-3\n0.1,1e-4\n0.05,1e-5\n").unwrap_err(),
    );
    assert!(
        e.contains("psd.csv line 4, column n_per_m = 0.05") && e.contains("strictly increasing"),
        "{e}"
    );
    let e = err_text(TabulatedPsd::from_csv("psd.csv", "n,psd_m3\n0.01,1e-3\n").unwrap_err());
    assert!(
        e.contains("psd.csv: line 1") && e.contains("no column `n_per_m`") && e.contains("found: n, psd_m3"),
        "{e}"
    );
}
