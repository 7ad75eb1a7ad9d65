//! Seeded realisations (docs/model.md §5, §9.5): band variance over many seeds against an
//! independent quadrature, the exact tiling of the band, the documented phase derivation, the
//! Hermite interpolation against direct summation, reproducibility and independence of seeds.

use crate::support;

use std::f64::consts::TAU;

use railsweep_model::irregularity::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use support::variance_by_simpson;

/// The spatial mean square of a realisation, about the process's known zero mean, sampled
/// through the public `eval` on the grid `x_i = i h`, `h = λ_min/8`, over `[0, length)`.
/// (Subtracting the sample mean would bias it low by `E[mean²]`.) For every `x`,
/// `E[η(x)²] = Σ a_k²/2`, so this is an unbiased estimate of the realised band variance.
fn spatial_mean_square(profile: &GeneratedProfile, spec: &IrregularitySpec) -> f64 {
    let h = spec.shortest_wavelength_m() / 8.0;
    let n = (profile.length_m() / h).floor() as usize;
    (0..n).map(|i| profile.eval(i as f64 * h).0.powi(2)).sum::<f64>() / n as f64
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    (m, var.sqrt())
}

fn spec(s: Spectrum, lo: f64, hi: f64) -> IrregularitySpec {
    IrregularitySpec::single(s, lo, hi).unwrap()
}

/// `Σ a_k²/2` of a realisation: the variance the harmonics carry.
fn harmonic_variance(p: &GeneratedProfile) -> f64 {
    p.parts()
        .iter()
        .map(|r| (0..r.cells()).map(|k| r.harmonic(k).1.powi(2) / 2.0).sum::<f64>())
        .sum()
}

/// The simulated length of the default run layout (docs/model.md §7) with a spectrum.
const LENGTH_M: f64 = 200.0;

/// Per seed, the spatial variance over `length` divided by `target`.
fn variance_ratios(
    spec: &IrregularitySpec,
    length: f64,
    seeds: std::ops::Range<u64>,
    target: f64,
) -> Vec<f64> {
    seeds
        .map(|s| spatial_mean_square(&GeneratedProfile::generate(spec, s, length).unwrap(), spec) / target)
        .collect()
}

/// The checks on a mean variance ratio `m` with standard error `se`; `tiling` is
/// `Σ a_k²/2 / ∫S − 1` of the realisations.
fn check_variance(label: &str, m: f64, se: f64, tiling: f64) {
    // The test must be able to see a 2 % error: 4 standard errors within 2 %.
    assert!(
        4.0 * se <= 0.02,
        "{label}: too few seeds for a 2 % test (SE {se})"
    );
    // docs/model.md §9.5: within 2 % of ∫S.
    assert!((m - 1.0).abs() <= 0.02, "{label}: mean variance ratio {m}");
    // And statistically: the estimator is unbiased for Σ a_k²/2, so the mean lies within 4.5
    // standard errors of 1 + tiling (family-wise false alarm < 1e-4 over the 7 checks).
    assert!(
        (m - 1.0 - tiling).abs() <= 4.5 * se,
        "{label}: {m} vs 1{tiling:+} ± {se}"
    );
}

#[test]
fn variance_over_seeds_matches_band_integral() {
    // The per-seed spread of the spatial variance falls with the window length, and is
    // smallest when the window is half the sample period (the harmonics are then nearly
    // orthogonal over it). Measured sd per seed: German/FRA 1–50 m ≈ 12 % over 800 m (period
    // 1.6 km); TB/T 2–200 m ≈ 10 % over 6.4 km (period 12.8 km, set by the tiling tolerance,
    // so the long window costs no more generation than 200 m); Sato ≈ 4.3 % over 200 m. The
    // seed counts give a standard error ≤ 0.5 %. The 200 m window itself is tested with the
    // composite below (German low 1–50 m, 4000 seeds).
    let cases: Vec<(IrregularitySpec, f64, u64)> = vec![
        (spec(Spectrum::GermanLow, 1.0, 50.0), 800.0, 800),
        (spec(Spectrum::GermanHigh, 1.0, 50.0), 800.0, 800),
        (spec(Spectrum::Fra(FraClass::Class6), 1.0, 50.0), 800.0, 800),
        (spec(Spectrum::ChinaHsr, 2.0, 200.0), 6400.0, 700),
        (spec(Spectrum::Sato { a: 4.15e-8 }, 0.01, 1.0), LENGTH_M, 100),
    ];
    for (i, (s, length, seeds)) in cases.iter().enumerate() {
        let target = variance_by_simpson(s);
        let seed0 = 1_000_000 * (i as u64 + 1);
        let r = variance_ratios(s, *length, seed0..seed0 + seeds, target);
        let (m, sd) = mean_sd(&r);
        let se = sd / (*seeds as f64).sqrt();
        let tiling =
            harmonic_variance(&GeneratedProfile::generate(s, seed0, *length).unwrap()) / target - 1.0;
        println!(
            "{:<28} over {length:>6} m, {seeds:>4} seeds: mean/∫S = {m:.5} ± {se:.5} (sd per seed {sd:.3}); \
             Σa²/2 / ∫S - 1 = {tiling:+.2e}",
            s.label()
        );
        check_variance(&s.label(), m, se, tiling);
    }
}

#[test]
fn composite_variance_over_seeds() {
    // The paper's two cases over the 200 m track. The composite 0.01–50 m is German low
    // (part 0) + Sato (part 1); its part 0 is bit-identical to the single-part German spec of
    // the same seed (asserted below), so E[V_comp] = E[V_german] + E[V_comp − V_german]: the
    // first term from 4000 German-only realisations (per-seed sd ≈ 30 % over 200 m, SE ≤ 0.5 %),
    // the second (spread ~1e-5 of the total) from 24 full composites. 4000 full composites
    // (0.12 s each for the 0.01 m grid) would estimate the same mean with the same standard
    // error, 20× slower. The German-only mean is also the 1–50 m case over 200 m.
    let comp = IrregularitySpec::paper_0_01_50m();
    let german = IrregularitySpec::paper_1_50m();
    let target_g = variance_by_simpson(&german);
    let target = variance_by_simpson(&comp);
    let seed0 = 7_000_000;
    let g = variance_ratios(&german, LENGTH_M, seed0..seed0 + 4000, target);
    let (mg, sdg) = mean_sd(&g);
    let se_g = sdg / (g.len() as f64).sqrt();
    let tiling_g =
        harmonic_variance(&GeneratedProfile::generate(&german, seed0, LENGTH_M).unwrap()) / target_g - 1.0;
    let mg_own = mg * target / target_g;
    println!(
        "{} over 200 m, 4000 seeds: mean/∫S = {mg_own:.5} ± {:.5} (sd per seed {sdg:.3}); Σa²/2 / ∫S - 1 = {tiling_g:+.2e}",
        german.label(),
        se_g * target / target_g
    );
    check_variance(&german.label(), mg_own, se_g * target / target_g, tiling_g);

    let mut d = Vec::new();
    let mut plain = Vec::new();
    for s in seed0..seed0 + 24 {
        let pc = GeneratedProfile::generate(&comp, s, LENGTH_M).unwrap();
        let pg = GeneratedProfile::generate(&german, s, LENGTH_M).unwrap();
        for k in 0..pg.parts()[0].cells() {
            assert_eq!(
                pc.parts()[0].harmonic(k),
                pg.parts()[0].harmonic(k),
                "part 0 = the single-part spec"
            );
        }
        let vc = spatial_mean_square(&pc, &comp) / target;
        let vg = spatial_mean_square(&pg, &comp) / target;
        plain.push(vc);
        d.push(vc - vg);
    }
    let (md, sdd) = mean_sd(&d);
    let se_d = sdd / (d.len() as f64).sqrt();
    let m = mg + md;
    let se = (se_g * se_g + se_d * se_d).sqrt();
    let (mp, sdp) = mean_sd(&plain);
    let tiling =
        harmonic_variance(&GeneratedProfile::generate(&comp, seed0, LENGTH_M).unwrap()) / target - 1.0;
    println!(
        "{} over 200 m: mean/∫S = {m:.5} ± {se:.5} (German part {mg:.5}, difference {md:.3e} ± {se_d:.1e}); \
         plain mean of the 24 composites {mp:.4} ± {:.4}; Σa²/2 / ∫S - 1 = {tiling:+.2e}",
        comp.label(),
        sdp / (plain.len() as f64).sqrt()
    );
    check_variance(&comp.label(), m, se, tiling);
    // The Sato part's share of the composite variance, E[D] = var_sato/var_total ≈ 2.1e-4,
    // within 4.5 standard errors of the mean difference.
    let sato_share = variance_by_simpson(&spec(Spectrum::Sato { a: 4.15e-8 }, 0.01, 1.0)) / target;
    assert!(
        (md - sato_share).abs() <= 4.5 * se_d,
        "{md} vs {sato_share} ± {se_d}"
    );
}

#[test]
fn cells_tile_the_band_exactly() {
    for (s, length) in [
        (spec(Spectrum::GermanLow, 1.0, 50.0), 200.0),
        (spec(Spectrum::ChinaHsr, 2.0, 200.0), 200.0),
        (spec(Spectrum::Fra(FraClass::Class3), 1.3, 77.0), 333.3),
        (IrregularitySpec::paper_0_01_50m(), 60.0),
    ] {
        let p = GeneratedProfile::generate(&s, 3, length).unwrap();
        for (part, r) in s.parts().iter().zip(p.parts()) {
            let [lo, hi] = part.band_omega();
            let n = r.cells();
            // N = ceil((Ω_hi − Ω_lo) L_p / 2π) with L_p = 2^j × 2 × length, j the smallest for
            // which the midpoint sum carries ∫S within TILING_REL_TOL (computed here again).
            let target = variance_by_simpson(&IrregularitySpec::new(vec![part.clone()]).unwrap());
            let carried = |cells: usize| {
                let d = (hi - lo) / cells as f64;
                (0..cells)
                    .map(|k| part.spectrum().psd_omega(lo + (k as f64 + 0.5) * d) * d)
                    .sum::<f64>()
            };
            let j = (0..31)
                .find(|j| ((hi - lo) * 2.0 * length * 2f64.powi(*j) / TAU).ceil() as usize == n)
                .expect("N is ceil((Ω_hi − Ω_lo) 2^j 2L / 2π)");
            assert!((carried(n) / target - 1.0).abs() <= TILING_REL_TOL * (1.0 + 1e-6));
            if j > 0 {
                let fewer = ((hi - lo) * 2.0 * length * 2f64.powi(j - 1) / TAU).ceil() as usize;
                assert!(
                    (carried(fewer) / target - 1.0).abs() > TILING_REL_TOL,
                    "L_p is the smallest"
                );
            }
            println!(
                "{} over {length} m: L_p = 2^{j} × {} m, N = {n}, N_fft = {}, Σ S(Ω_k)ΔΩ / ∫S - 1 = {:+.2e}",
                part.label(),
                2.0 * length,
                r.n_fft(),
                carried(n) / target - 1.0
            );
            // First and last cell edges are the band edges (to rounding, 1e-12 relative).
            let (o0, _, _) = r.harmonic(0);
            let (on, _, _) = r.harmonic(n - 1);
            assert!((o0 - 0.5 * r.d_omega() - lo).abs() <= 1e-12 * hi, "{}", s.label());
            assert!((on + 0.5 * r.d_omega() - hi).abs() <= 1e-12 * hi, "{}", s.label());
            assert!(
                r.period_m() >= 2.0 * length * 2f64.powi(j) * (1.0 - 1e-12),
                "period {}",
                r.period_m()
            );
            assert!(r.dx_m() <= part.band_m()[0] / 32.0, "dx {} > λ_min/32", r.dx_m());
            // Amplitudes a_k = sqrt(2 S(Ω_k) ΔΩ) (1e-14: one sqrt and two products).
            for k in [0, n / 3, n - 1] {
                let (o, a, _) = r.harmonic(k);
                assert!((o - (lo + (k as f64 + 0.5) * r.d_omega())).abs() <= 1e-12 * hi);
                let want = (2.0 * part.spectrum().psd_omega(o) * r.d_omega()).sqrt();
                assert!((a / want - 1.0).abs() < 1e-14);
            }
        }
        // Midpoint rule on exactly tiled cells: Σ a_k²/2 = Σ S(Ω_k) ΔΩ ≈ ∫ S. Its leading error is
        // Σ ΔΩ³ S''(Ω_k)/24; the bound below is twice that sum's magnitude (S'' by central
        // differences), covering the higher-order terms.
        let target = variance_by_simpson(&s);
        let mut bound = 0.0;
        for (part, r) in s.parts().iter().zip(p.parts()) {
            for k in 0..r.cells() {
                let (o, _, _) = r.harmonic(k);
                let e = 1e-3 * r.d_omega();
                let f = |x: f64| part.spectrum().psd_omega(x);
                let s2 = (f(o + e) - 2.0 * f(o) + f(o - e)) / (e * e);
                bound += 2.0 * r.d_omega().powi(3) * s2.abs() / 24.0;
            }
        }
        let got = harmonic_variance(&p);
        println!(
            "{} over {length} m: Σa²/2 / ∫S - 1 = {:+.3e} (bound {:.3e})",
            s.label(),
            got / target - 1.0,
            bound / target
        );
        assert!((got - target).abs() <= bound, "{}", s.label());
    }
}

#[test]
fn phases_follow_the_documented_derivation() {
    // Part p draws φ_k = 2π u_k, u_k = rng.random::<f64>() in k order from
    // ChaCha8Rng::seed_from_u64(seed) on stream p. Reproduced here bit for bit.
    let s = IrregularitySpec::paper_0_01_50m();
    for seed in [0u64, 1, 0xDEAD_BEEF, u64::MAX] {
        let p = GeneratedProfile::generate(&s, seed, 30.0).unwrap();
        for (index, r) in p.parts().iter().enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(index as u64);
            for k in 0..r.cells() {
                let phi = TAU * rng.random::<f64>();
                assert_eq!(
                    r.harmonic(k).2.to_bits(),
                    phi.to_bits(),
                    "seed {seed} part {index} k {k}"
                );
            }
        }
    }
}

#[test]
fn hermite_interpolation_against_direct_summation() {
    // Direct summation η = Σ a_k cos(Ω_k x + φ_k), η' = −Σ a_k Ω_k sin(Ω_k x + φ_k) at random
    // points. Bounds, per harmonic summed: cubic Hermite value error ≤ dx⁴/384 · a Ω⁴, slope
    // error ≤ √3/216 · dx³ · a Ω⁴ (Birkhoff–Priver); since Ω dx ≤ 2π/32 the value bound is
    // ≤ (2π/32)⁴/384 ≈ 3.9e-6 of Σ a_k. Plus rounding: the cosine arguments Ω x carry an error
    // ≤ Ω x ε, so allow 64 ε Σ a_k (1 + Ω_k x) (and × Ω_k for the slope).
    let mut pick = ChaCha8Rng::seed_from_u64(20240611);
    for (s, length) in [
        (spec(Spectrum::GermanLow, 1.0, 50.0), 200.0),
        (spec(Spectrum::ChinaHsr, 2.0, 200.0), 200.0),
        (spec(Spectrum::Sato { a: 4.15e-8 }, 0.01, 1.0), 20.0),
        (IrregularitySpec::paper_0_01_50m(), 20.0),
    ] {
        let p = GeneratedProfile::generate(&s, 77, length).unwrap();
        let harmonics: Vec<(f64, f64, f64, f64)> = p
            .parts()
            .iter()
            .flat_map(|r| {
                (0..r.cells()).map(move |k| {
                    let (o, a, phi) = r.harmonic(k);
                    (o, a, phi, r.dx_m())
                })
            })
            .collect();
        let value_bound: f64 = harmonics
            .iter()
            .map(|(o, a, _, dx)| dx.powi(4) / 384.0 * a * o.powi(4))
            .sum();
        let slope_bound: f64 = harmonics
            .iter()
            .map(|(o, a, _, dx)| 3f64.sqrt() / 216.0 * dx.powi(3) * a * o.powi(4))
            .sum();
        let sum_a: f64 = harmonics.iter().map(|h| h.1).sum();
        assert!(value_bound <= (TAU / 32.0).powi(4) / 384.0 * sum_a * (1.0 + 1e-12));
        let (mut worst_v, mut worst_s) = (0.0f64, 0.0f64);
        let mut points: Vec<f64> = (0..400).map(|_| pick.random::<f64>() * length).collect();
        points.extend([0.0, length]);
        for x in points {
            let (mut eta, mut slope, mut round_v, mut round_s) = (0.0, 0.0, 0.0, 0.0);
            for (o, a, phi, _) in &harmonics {
                let arg = o * x + phi;
                eta += a * arg.cos();
                slope -= a * o * arg.sin();
                round_v += 64.0 * f64::EPSILON * a * (1.0 + o * x);
                round_s += 64.0 * f64::EPSILON * a * o * (1.0 + o * x);
            }
            let (ge, gs) = p.eval(x);
            assert!(
                (ge - eta).abs() <= value_bound + round_v,
                "{} x = {x}: η {ge} vs {eta}",
                s.label()
            );
            assert!(
                (gs - slope).abs() <= slope_bound + round_s,
                "{} x = {x}: η' {gs} vs {slope}",
                s.label()
            );
            worst_v = worst_v.max((ge - eta).abs() / (value_bound + round_v));
            worst_s = worst_s.max((gs - slope).abs() / (slope_bound + round_s));
        }
        println!(
            "{}: value bound {value_bound:.2e} m ({:.2e} of Σa), worst error/bound {worst_v:.3}; slope bound \
             {slope_bound:.2e}, worst error/bound {worst_s:.3}",
            s.label(),
            value_bound / sum_a
        );
    }
}

#[test]
fn same_seed_same_bits() {
    let s = IrregularitySpec::paper_0_01_50m();
    let a = GeneratedProfile::generate(&s, 12345, 50.0).unwrap();
    let b = GeneratedProfile::generate(&s, 12345, 50.0).unwrap();
    let c = GeneratedProfile::generate(&s, 12346, 50.0).unwrap();
    let mut differ = 0;
    for i in 0..=20_000 {
        let x = 50.0 * i as f64 / 20_000.0;
        let (ea, sa) = a.eval(x);
        let (eb, sb) = b.eval(x);
        assert_eq!(
            (ea.to_bits(), sa.to_bits()),
            (eb.to_bits(), sb.to_bits()),
            "x = {x}"
        );
        if c.eval(x).0 != ea {
            differ += 1;
        }
    }
    assert!(
        differ > 19_000,
        "another seed gives another profile ({differ} of 20001 points differ)"
    );
    // Also through serde: the spec read back gives the same bits.
    let s2: IrregularitySpec = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    let d = GeneratedProfile::generate(&s2, 12345, 50.0).unwrap();
    assert_eq!(a.eval(17.3).0.to_bits(), d.eval(17.3).0.to_bits());
}

#[test]
fn different_seeds_are_uncorrelated() {
    // Pairs of consecutive seeds (2j, 2j+1), j < M = 2000: under independence the sample
    // correlation of η at a fixed x over the M pairs is ≈ N(0, 1/M), so |ρ| ≤ 4.5/√M (= 0.10;
    // three positions, family-wise false alarm < 2e-5).
    let s = spec(Spectrum::GermanLow, 1.0, 50.0);
    let m = 2000;
    let xs = [0.0, 100.0, 200.0];
    let mut a = vec![Vec::new(); 3];
    let mut b = vec![Vec::new(); 3];
    for j in 0..m {
        let p = GeneratedProfile::generate(&s, 2 * j, LENGTH_M).unwrap();
        let q = GeneratedProfile::generate(&s, 2 * j + 1, LENGTH_M).unwrap();
        for (i, x) in xs.iter().enumerate() {
            a[i].push(p.eval(*x).0);
            b[i].push(q.eval(*x).0);
        }
    }
    let corr = |u: &[f64], v: &[f64]| {
        let (mu, su) = mean_sd(u);
        let (mv, sv) = mean_sd(v);
        u.iter().zip(v).map(|(x, y)| (x - mu) * (y - mv)).sum::<f64>() / ((u.len() - 1) as f64 * su * sv)
    };
    let bound = 4.5 / (m as f64).sqrt();
    for i in 0..3 {
        let r = corr(&a[i], &b[i]);
        println!(
            "x = {} m: correlation of seeds 2j and 2j+1 over {m} pairs: {r:+.4} (bound {bound:.3})",
            xs[i]
        );
        assert!(r.abs() <= bound, "x = {}: ρ = {r}", xs[i]);
    }
    // The two part streams of one seed: the phases of part 0 and the first as many of part 1,
    // n = 392 values, |ρ| ≤ 4.5/√n.
    let p = GeneratedProfile::generate(&IrregularitySpec::paper_0_01_50m(), 9, LENGTH_M).unwrap();
    let n = p.parts()[0].cells();
    let u: Vec<f64> = (0..n).map(|k| p.parts()[0].harmonic(k).2).collect();
    let v: Vec<f64> = (0..n).map(|k| p.parts()[1].harmonic(k).2).collect();
    let r = corr(&u, &v);
    println!(
        "phases of stream 0 vs stream 1 (n = {n}): ρ = {r:+.4} (bound {:.3})",
        4.5 / (n as f64).sqrt()
    );
    assert!(r.abs() <= 4.5 / (n as f64).sqrt());
}

#[test]
fn generation_errors() {
    let s = IrregularitySpec::paper_1_50m();
    let e = GeneratedProfile::generate(&s, 1, 0.0).unwrap_err().to_string();
    assert!(e.contains("length_m = 0") && e.contains("> 0"), "{e}");
    let e = GeneratedProfile::generate_with_period(&s, 1, 200.0, 300.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("period_m = 300") && e.contains("400"), "{e}");
    let p = GeneratedProfile::generate_with_period(&s, 1, 200.0, 1000.0).unwrap();
    assert!(p.parts()[0].period_m() >= 1000.0 * (1.0 - 1e-12));
    assert_eq!(p.length_m(), 200.0);
    let _ = p.eval(200.0);
}

#[test]
#[should_panic(expected = "evaluated at x = 200.5 m, outside its [0, 200] m")]
fn generated_profile_refuses_x_outside_its_length() {
    let p = GeneratedProfile::generate(&IrregularitySpec::paper_1_50m(), 1, 200.0).unwrap();
    let _ = p.eval(200.5);
}
