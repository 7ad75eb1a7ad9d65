//! `Stepper::change_matrices` of Newmark against a stepper built anew: a system that changes its
//! M, C, K in a few rows (a softer pad over some stations, then those stations back and others
//! softer, then a heavier rail over some) must step on as a fresh `Newmark::new` of the new
//! matrices does, from the same state. The update redoes only the changed rows, the block copies
//! of those rows and the factor from the first changed block, and keeps the compliance columns
//! whose range holds no changed row: every number is then the fresh stepper's, bit for bit,
//! with and without a wheel rolling over the changes.
use crate::common;

use common::{layered_track, rolling_wheel, TestSystem};
use railsweep_integrator::{Matrices, Newmark, NewtonOptions, State, Stepper, SymBand};

const FORCE_SCALE: f64 = 2300.0 * 9.81;

fn newmark(sys: &TestSystem, dt: f64) -> Newmark {
    let opts = NewtonOptions {
        rel_tol: 1e-12,
        max_iter: 20,
        force_scale: FORCE_SCALE,
    };
    Newmark::new(sys, dt, opts).unwrap()
}

/// The layered track of 48 stations (a joint every 7), with the sprung wheel rolling from node
/// 6 at 200 nodes/s on a Hertz contact when `wheel`, else a harmonic force of 5 kN at 80 Hz on
/// the rail at station 15 (where the pad changes first).
fn base(wheel: bool) -> (TestSystem, Vec<usize>) {
    let (mut sys, rail) = layered_track(48, 7);
    if !wheel {
        sys.f1[rail[15]] = 5e3;
        sys.omega_f = 2.0 * std::f64::consts::PI * 80.0;
    } else {
        sys.couplings.push(rolling_wheel(&rail, 200.0, 1e-5, FORCE_SCALE));
    }
    (sys, rail)
}

/// `sys` with the pad (rail to slab, stiffness and damping) of stations `stations` scaled by
/// `factor`, and the rail mass there by `mass_factor`.
fn changed(
    sys: &TestSystem,
    rail: &[usize],
    stations: std::ops::Range<usize>,
    factor: f64,
    mass_factor: f64,
) -> TestSystem {
    let mut out = sys.clone();
    let pad = |m: &mut SymBand, r: usize, v: f64| {
        m.add(r, r, v);
        m.add(r + 1, r + 1, v);
        m.add(r + 1, r, -v);
    };
    for s in stations {
        let r = rail[s];
        pad(&mut out.k, r, (factor - 1.0) * 6e7);
        pad(&mut out.c, r, (factor - 1.0) * 5e4);
        out.m.add(r, r, (mass_factor - 1.0) * 20.0);
    }
    out
}

fn matrices(sys: &TestSystem) -> Matrices {
    Matrices {
        mass: sys.m.clone(),
        damping: sys.c.clone(),
        stiffness: sys.k.clone(),
        block_partition: sys.partition.clone(),
    }
}

fn bits(s: &State) -> Vec<u64> {
    s.x.iter().chain(&s.v).chain(&s.a).map(|x| x.to_bits()).collect()
}

/// Steps one stepper over the phases' systems (changing its matrices between phases) and, from
/// the same state at each change, a stepper built anew for that phase, and a third that never
/// changes its matrices; returns whether the first two agreed bit for bit at every step, and
/// the largest difference of the third's displacements from the first's, relative to the
/// largest displacement (the changes must matter).
fn run(wheel: bool, steps: usize) -> (bool, f64) {
    run_partitions(wheel, steps, false)
}

/// [`run`], with the changed matrices of the second and fourth phases handed with another
/// block partition (neighbouring blocks merged pairwise) when `repartition`.
fn run_partitions(wheel: bool, steps: usize, repartition: bool) -> (bool, f64) {
    let dt = 1e-4;
    let (sys0, rail) = base(wheel);
    let mut phases = [
        sys0.clone(),
        changed(&sys0, &rail, 14..17, 0.3, 1.0),
        changed(&sys0, &rail, 40..44, 0.5, 1.0),
        changed(&sys0, &rail, 40..44, 0.5, 1.6),
    ];
    if repartition {
        for p in [1, 3] {
            phases[p].partition = phases[p].partition.as_deref().map(common::merge_pairs);
        }
    }
    let mut kept = newmark(&phases[0], dt);
    let mut unchanged = kept.clone();
    let mut s = State::for_system(&phases[0]);
    s.x[1] = 1e-4;
    s.x[0] = 1e-4 + 2000.0 * 9.81 / 2e6;
    kept.initialise(&phases[0], &mut s);
    let mut u = s.clone();
    let (mut identical, mut effect) = (true, 0.0_f64);
    for (p, sys) in phases.iter().enumerate() {
        let mut fresh = newmark(sys, dt);
        if p > 0 {
            // The system the stepper was built for hands the new matrices (as a moving window
            // does after a shift); its own M, C, K stay those of the first phase.
            kept.change_matrices(&phases[0], matrices(sys), s.t).unwrap();
        }
        let mut f = s.clone();
        for _ in 0..steps {
            kept.step(sys, &mut s).unwrap();
            fresh.step(sys, &mut f).unwrap();
            unchanged.step(&phases[0], &mut u).unwrap();
            identical &= bits(&s) == bits(&f);
            let scale = s.x.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let d =
                s.x.iter()
                    .zip(&u.x)
                    .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            effect = effect.max(d / scale);
        }
    }
    (identical, effect)
}

#[test]
fn without_couplings_the_changed_stepper_is_a_new_one_bit_for_bit() {
    let (identical, effect) = run(false, 150);
    assert!(identical);
    assert!(effect > 1e-6, "the changes move x by {effect:.3e} only");
}

#[test]
fn with_a_wheel_over_the_changes_the_kept_columns_give_the_new_stepper_bit_for_bit() {
    // 300 steps a phase: the wheel rolls from station 6 to 30, over the first change while it
    // is in place; the columns it uses then reach neither of the later changes (stations
    // 40–43), so they are kept, and are the new stepper's: on the rows of a change they are
    // zero (truncated), so the change leaves their stored entries as they are.
    let (identical, effect) = run(true, 300);
    assert!(identical);
    assert!(effect > 1e-6, "the changes move x by {effect:.3e} only");
}

#[test]
fn with_another_block_partition_the_changed_stepper_is_a_new_one_bit_for_bit() {
    // A moving mesh whose stations move through the numbering hands its matrices with their
    // own partition (Matrices::block_partition): the stepper rebuilds its block copies and
    // factors for it, and steps as a stepper built anew with that partition, with the wheel
    // rolling over the changes; back to the first partition likewise.
    let (identical, effect) = run_partitions(true, 300, true);
    assert!(identical);
    assert!(effect > 1e-6, "the changes move x by {effect:.3e} only");
}
