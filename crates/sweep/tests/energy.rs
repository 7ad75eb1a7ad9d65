//! docs/model.md §9.4: on an undamped coupled job the energy balance must include the work of the
//! moving contacts (the balance and its terms: crate::support::energy). Newmark integrates the
//! balance to second order: the residual `E(t) − E(0) − W(t)` must be small against the energy
//! exchanged and fall ≈ 4× when dt is halved.

use crate::support::energy::balance;

use serde_json::json;

/// Runs the undamped job at `dt` and returns (worst residual, largest |W|) in J.
fn balance_at(dt: f64) -> (f64, f64) {
    // A 1.5 m, 0.5 mm dip under crh380a at 300 km/h on crts2, every damper removed.
    let raw = json!({
        "vehicle": "crh380a", "track": "crts2", "speed_kmh": 300,
        "irregularity": {"dip": {"start_m": 75.0, "length_m": 1.5, "depth_m": 0.5e-3}},
        "layout": {"track_length_m": 130.0}
    });
    let m = balance(&raw, dt);
    (m.worst_residual, m.max_abs_work)
}

#[test]
fn the_energy_balance_includes_the_work_of_the_moving_contacts() {
    // dt 1e-4 is not yet in the asymptotic range of the balance error (measured ratio 2.65 from
    // 1e-4 to 5e-5, 4.21 from 5e-5 to 2.5e-5), so the order is measured on the finer pair.
    let (r1, w1) = balance_at(5e-5);
    let (r2, w2) = balance_at(2.5e-5);
    eprintln!(
        "energy balance: dt 5e-5 residual {r1:.3e} J of |W| {w1:.3e} J; dt 2.5e-5 residual {r2:.3e} J of {w2:.3e} J; ratio {:.2}",
        r1 / r2
    );
    // The contacts exchange real energy with the system (the dip and the fastener-rate
    // stiffness variation), so the balance is not a trivial 0 = 0.
    assert!(w1 > 1.0, "the moving contacts did almost no work: {w1} J");
    // Second order: halving dt divides the residual by ≈ 4 (3 leaves room for the next-order
    // terms).
    assert!(r1 / r2 > 3.0, "residual {r1} → {r2}: not second order");
    // Without the contacts' work the balance would be off by |W| itself; with it, it closes to
    // well under 0.1 % of the energy exchanged (measured 3.6e-5).
    assert!(r2 < 1e-3 * w2, "residual {r2} J against |W| {w2} J");
}
