//! docs/model.md §3, "Local defects", on a full job: a soft spot in the subgrade raises the
//! contact-force oscillation of the wheel passing over it, on an otherwise smooth, uniform track;
//! and a void of zero length gives the same summary, to the bit, as no defect.

use crate::support;

use railsweep_sweep::job::runner::run_job;
use railsweep_sweep::job::spec::JobSpec;
use serde_json::{json, Value};

fn job(defects: Value) -> JobSpec {
    // crh380a on crts2 at 300 km/h, smooth rail, 130 m: the front wheel runs from 40 m to 100 m.
    let raw = json!({
        "vehicle": "crh380a", "track": {"preset": "crts2", "defects": defects}, "speed_kmh": 300,
        "irregularity": "none", "layout": {"track_length_m": 130.0}, "output": {"history_stride": 1}
    });
    support::typed_job(&raw)
}

/// Front-wheel positions and `P₁ − P0` (kN) of a job, every step.
fn wheel1_force_kn(spec: &JobSpec) -> (Vec<f64>, Vec<f64>) {
    let out = run_job(spec).unwrap();
    let p0 = out.summary.get("p0_kn").unwrap();
    let x = out.history.column("x_front_m").unwrap().to_vec();
    let p = out
        .history
        .column("contact_force_w1_kn")
        .unwrap()
        .iter()
        .map(|p| p - p0)
        .collect();
    (x, p)
}

/// The largest `|f|` while the front wheel is inside `[a, b]`.
fn max_in(x: &[f64], f: impl Fn(usize) -> f64, a: f64, b: f64) -> f64 {
    (0..x.len())
        .filter(|&i| (a..=b).contains(&x[i]))
        .fold(0.0, |m, i| m.max(f(i).abs()))
}

#[test]
fn a_soft_spot_raises_the_contact_force_oscillation_where_the_wheel_passes_it() {
    // Subgrade at 20 % of K30 over 5 m from 70 m; the wheel is watched over 65–85 m, and over
    // 45–60 m, before the spot's static influence (the base on the subgrade decays with
    // β ≈ 0.9 1/m, e^{-9} over 10 m).
    let (x, soft) = wheel1_force_kn(&job(
        json!([{"kind": "subgrade", "start_m": 70.0, "length_m": 5.0, "factor": 0.2}]),
    ));
    let (xi, intact) = wheel1_force_kn(&job(json!([])));
    assert_eq!(x, xi);
    let d_soft = max_in(&x, |i| soft[i], 65.0, 85.0);
    let d_intact = max_in(&x, |i| intact[i], 65.0, 85.0);
    let change_at = max_in(&x, |i| soft[i] - intact[i], 65.0, 85.0);
    let change_before = max_in(&x, |i| soft[i] - intact[i], 45.0, 60.0);
    eprintln!(
        "max |P1 - P0| over 65-85 m: soft spot {d_soft:.4} kN, intact {d_intact:.4} kN (x{:.2}); \
         max |P1,soft - P1,intact| over 65-85 m {change_at:.4} kN, over 45-60 m {change_before:.2e} kN",
        d_soft / d_intact
    );
    // The intact smooth track excites the wheel only through the fastener spacing and the start
    // from rest; the soft spot raises the oscillation where the wheel passes it (measured ×1.77),
    // by a change that is nearly absent before the spot (measured 0.74 kN against 6.4e-3 kN, ×116):
    // demand ×1.4 and ×20.
    assert!(d_soft > 1.4 * d_intact, "{d_soft} vs {d_intact}");
    assert!(change_at > 20.0 * change_before, "{change_at} vs {change_before}");
}

#[test]
fn a_void_of_zero_length_gives_the_same_summary_to_the_bit() {
    let none = run_job(&job(json!([]))).unwrap();
    let zero = run_job(&job(
        json!([{"kind": "ca_mortar", "start_m": 70.0, "length_m": 0.0, "factor": 0.0}]),
    ))
    .unwrap();
    for col in [
        "contact_force_max_kn",
        "contact_force_min_kn",
        "rail_disp_max_mm",
        "ca_mortar_stress_max_kpa",
        "slab_acc_max_ms2",
    ] {
        let (a, b) = (none.summary.get(col).unwrap(), zero.summary.get(col).unwrap());
        assert_eq!(a.to_bits(), b.to_bits(), "{col}: {a} vs {b}");
    }
    // Histories to the bit (NaN, the subgrade strain without a thickness, included).
    for ((name, a), (_, b)) in none.history.columns.iter().zip(&zero.history.columns) {
        assert!(a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits()), "{name}");
    }
}
