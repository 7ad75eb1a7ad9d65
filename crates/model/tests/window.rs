//! The moving computational window (docs/model.md §7, "Moving window"): its jump is the whole
//! track's state moved one period on, and it starts from the whole track's static equilibrium.

use railsweep_integrator::System as _;
use railsweep_model::coupled::{CoupledSystem, RunLayout};
use railsweep_model::equilibrium::static_equilibrium;
use railsweep_model::irregularity::{Profile, Ramp, RampedProfile};
use railsweep_model::params::ContactKind;
use railsweep_model::presets;
use railsweep_model::track::Track;
use railsweep_model::train::Train;
use railsweep_model::window::WindowMargins;

const MARGINS: WindowMargins = WindowMargins {
    behind_m: 20.0,
    ahead_m: 30.0,
};

/// The same run on the whole track and in a window.
fn pair(track: &str, n_periods: usize) -> (CoupledSystem, CoupledSystem) {
    let v = presets::vehicle("crh380a").unwrap();
    let tp = presets::track(track).unwrap();
    let length_m = n_periods as f64 * tp.period_m();
    let speed = 300.0 / 3.6;
    let times = RunLayout::default().times(&v, length_m, speed).unwrap();
    let make = |windowed: bool| {
        let track = Track::new(&tp, 4, length_m).unwrap();
        let profile =
            RampedProfile::new(Profile::Smooth, Ramp::new(times.ramp_start_m, 10.0).unwrap()).unwrap();
        let args = (
            ContactKind::Worn,
            speed,
            times.wheel_start_m.as_slice(),
            times.window_close_s,
        );
        let car = Train::single(v.clone());
        if windowed {
            CoupledSystem::new_windowed(&car, track, &MARGINS, args.0, args.1, args.2, args.3, profile)
        } else {
            CoupledSystem::new_train(&car, track, args.0, args.1, args.2, args.3, profile)
        }
        .unwrap()
    };
    (make(false), make(true))
}

/// A time at which the window has jumped `k` times.
fn time_of_jumps(sys: &CoupledSystem, k: usize) -> f64 {
    let m = sys.window().unwrap();
    let t = (m.behind_m + (k as f64 + 0.5) * m.period_m - m.last_wheel_start_m) / m.speed_m_per_s;
    assert_eq!(m.jumps(t), k);
    t
}

#[test]
fn a_jump_moves_the_whole_track_state_one_period_on() {
    // The whole track's static state, read into the window at k jumps and shifted by the jump
    // map, is the same state read at k + 1 jumps, bit for bit, except in the new front period
    // and at the right slab node of the joint the window's old end becomes (at rest after a
    // jump; the whole track's values there are below 1e-15 m, 30 m ahead of the first wheel).
    for (track, n) in [("crts2", 200), ("crts1", 26)] {
        let (full, win) = pair(track, n);
        let st = static_equilibrium(&full).unwrap();
        let map = win.window().unwrap().clone();
        let n_win = win.n_dof();
        for k in [0, 3] {
            let (t0, t1) = (time_of_jumps(&win, k), time_of_jumps(&win, k + 1));
            // The whole track's values at the window's DOFs after k jumps (window DOF l holds
            // whole-track DOF l + k·D away from the window's first station).
            let read = |k: usize| {
                let mut v = vec![f64::NAN; n_win];
                for (l, x) in v.iter_mut().enumerate().skip(map.first_track_dof) {
                    *x = st.x[l + k * map.dofs_per_period];
                }
                for x in v.iter_mut().take(map.first_track_dof) {
                    *x = 0.0;
                }
                // The window's end station is a free end where the whole track has a joint:
                // its numbering differs, so it is not read.
                for x in v.iter_mut().skip(n_win - map.last_station_dofs) {
                    *x = f64::NAN;
                }
                v
            };
            let mut shifted = read(k);
            let shift = win.dof_shift(t0, t1).expect("one jump between t0 and t1");
            assert_eq!(shift.times, 1);
            shift.apply(&mut shifted);
            let want = read(k + 1);
            let front = map.n_window_dof - map.dofs_per_period;
            let (mut compared, mut front_max) = (0, 0.0f64);
            for i in 0..n_win {
                if i < map.first_track_dof + map.first_station_dofs || want[i].is_nan() {
                    continue;
                }
                if shift.source[i] == railsweep_integrator::AT_REST {
                    assert!(
                        i >= map.first_track_dof + front - 2,
                        "{track}: DOF {i} at rest behind the front period"
                    );
                    assert_eq!(
                        shifted[i], 0.0,
                        "{track}: DOF {i} of the new front period is not at rest"
                    );
                    front_max = front_max.max(want[i].abs());
                } else if !shifted[i].is_nan() {
                    assert_eq!(shifted[i].to_bits(), want[i].to_bits(), "{track}: DOF {i}");
                    compared += 1;
                }
            }
            assert!(compared > n_win / 2, "{track}: only {compared} DOFs compared");
            assert!(
                front_max < 1e-15,
                "{track}: whole-track value {front_max} m in the new front period"
            );
        }
    }
}

#[test]
fn the_window_starts_from_the_whole_track_static_equilibrium() {
    // The vehicle at rest on smooth track: the window's static state equals the whole track's
    // over the window to 1e-15 m (measured 3.9e-16 on crts2, 2.5e-17 on crts1: the free ends of
    // the window lie 20 m behind and 30 m ahead of the wheels, where the deflection has decayed
    // to rounding), and every wheel carries P0.
    for (track, n) in [("crts2", 200), ("crts1", 26)] {
        let (full, win) = pair(track, n);
        let (sf, sw) = (
            static_equilibrium(&full).unwrap(),
            static_equilibrium(&win).unwrap(),
        );
        let map = win.window().unwrap().clone();
        let mut worst = 0.0f64;
        for (g, x) in sf.x.iter().enumerate() {
            if let Some(l) = map.local_dof(g, 0.0) {
                worst = worst.max((x - sw.x[l]).abs());
            }
        }
        assert!(worst < 1e-15, "{track}: window vs whole track {worst} m");
        for j in 0..4 {
            let p0 = win.p0_n();
            assert!((sw.contact_force_n[j] - p0).abs() <= 1e-9 * p0);
        }
        assert!(win.n_dof() < full.n_dof(), "{track}: the window is not smaller");
    }
}

/// A windowed system shifts its DOFs between steps, which the lock-stepped lanes of a batch do
/// not do: the batch refuses it (as the first lane and as a joining lane), so a sweep runs it
/// alone; the same run on the whole track is accepted.
#[test]
fn a_batch_refuses_a_windowed_system() {
    use railsweep_integrator::{BatchError, BatchNewmark, NewtonOptions};
    let (whole, windowed) = pair("crts2", 400);
    assert!(windowed.shifts_dofs() && !whole.shifts_dofs());
    let newton = NewtonOptions::with_force_scale(whole.p0_n());
    let err = BatchNewmark::new(&windowed, 1e-4, newton, 2).unwrap_err();
    assert_eq!(err, BatchError::ShiftsDofs);
    let batch = BatchNewmark::new(&whole, 1e-4, newton, 2).unwrap();
    assert_eq!(batch.check(&windowed), Err(BatchError::ShiftsDofs));
    assert_eq!(batch.check(&whole), Ok(()));
}

/// The whole run of [`pair`] on 400 periods of crts2 (260 m), the track built by `build` from
/// its length, on the whole track and in the window.
fn pair_on(build: &dyn Fn(f64) -> Track) -> (CoupledSystem, CoupledSystem) {
    let v = presets::vehicle("crh380a").unwrap();
    let length_m = 400.0 * presets::track("crts2").unwrap().period_m();
    let speed = 300.0 / 3.6;
    let times = RunLayout::default().times(&v, length_m, speed).unwrap();
    let make = |windowed: bool| {
        let track = build(length_m);
        let profile =
            RampedProfile::new(Profile::Smooth, Ramp::new(times.ramp_start_m, 10.0).unwrap()).unwrap();
        let (c, w, t) = (
            ContactKind::Worn,
            times.wheel_start_m.as_slice(),
            times.window_close_s,
        );
        let car = Train::single(v.clone());
        if windowed {
            CoupledSystem::new_windowed(&car, track, &MARGINS, c, speed, w, t, profile)
        } else {
            CoupledSystem::new_train(&car, track, c, speed, w, t, profile)
        }
        .unwrap()
    };
    (make(false), make(true))
}

/// [`pair_on`] crts2 with `defects`.
fn pair_with(defects: Vec<railsweep_model::track::defects::Defect>) -> (CoupledSystem, CoupledSystem) {
    let mut tp = presets::track("crts2").unwrap();
    tp.defects = defects;
    pair_on(&|length_m| Track::new(&tp, 4, length_m).unwrap())
}

/// Checks that after every jump over a change (`inside(lo, hi)`: a change reaches into
/// `[lo, hi]`), the window's K, C and M equal the whole track's over the stretch it covers,
/// entry by entry (C plus the uniform window's absorbers), away from the window's two end
/// stations (free ends where the whole track goes on); the whole track is assembled at absolute
/// positions, the window at positions kP less, so they agree to the rounding of the positions
/// (1e-9 of the largest entry allows it). A jump that no change reaches before or after keeps the
/// window's matrices (None). Returns the jumps with and without new matrices.
fn check_stretches(
    full: &CoupledSystem,
    win: &CoupledSystem,
    inside: &dyn Fn(f64, f64) -> bool,
) -> (usize, usize) {
    let (full_u, win_u) = pair_with(Vec::new());
    assert!(win.changes_matrices() && !full.changes_matrices() && !win_u.changes_matrices());
    let map = win.window().unwrap().clone();
    let n_win = win.n_dof();
    let interior = map.first_track_dof + map.first_station_dofs..n_win - map.last_station_dofs;
    let kd = win.stiffness().kd();
    let max_abs = |b: &railsweep_integrator::SymBand| b.data().iter().fold(0.0f64, |a, &v| a.max(v.abs()));
    let (k_scale, c_scale, m_scale) = (
        max_abs(full.stiffness()),
        max_abs(win.damping()),
        max_abs(full.mass()),
    );
    let (mut changed, mut unchanged) = (0, 0);
    for k in 1..map.max_jumps {
        let (t0, t1) = (time_of_jumps(win, k - 1), time_of_jumps(win, k));
        let Some(m) = win.matrices_after_shift(t0, t1) else {
            let (lo, hi) = (
                (k - 1) as f64 * map.period_m,
                k as f64 * map.period_m + map.length_m(),
            );
            assert!(!inside(lo, hi), "k = {k}: no matrices while a change is inside");
            unchanged += 1;
            continue;
        };
        changed += 1;
        let d = k * map.dofs_per_period;
        for i in interior.clone() {
            for j in i.saturating_sub(kd).max(interior.start)..=i {
                let (a, b) = (m.stiffness.get(i, j), full.stiffness().get(i + d, j + d));
                assert!(
                    (a - b).abs() <= 1e-9 * k_scale,
                    "k = {k}: K({i}, {j}) {a} against {b}"
                );
                let absorber = win_u.damping().get(i, j) - full_u.damping().get(i + d, j + d);
                let (c_win, c_full) = (m.damping.get(i, j), full.damping().get(i + d, j + d));
                assert!(
                    (c_win - c_full - absorber).abs() <= 1e-9 * c_scale,
                    "k = {k}: C({i}, {j}) {c_win} against {c_full} + absorber {absorber}"
                );
                let (m_win, m_full) = (m.mass.get(i, j), full.mass().get(i + d, j + d));
                assert!(
                    (m_win - m_full).abs() <= 1e-9 * m_scale,
                    "k = {k}: M({i}, {j}) {m_win} against {m_full}"
                );
            }
        }
    }
    (changed, unchanged)
}

#[test]
fn over_a_defect_the_window_takes_the_whole_track_matrices_of_the_stretch_it_covers() {
    // A 1.3 m CA void and a broken pad (fastener 110, at 71.825 m): after every jump that a
    // defect reaches, the window's K equals the whole track's over the stretch [kP, kP + nP],
    // entry by entry, and its C the whole track's plus the uniform window's absorbers, away from
    // the window's two end stations (free ends where the whole track goes on). The whole track
    // is assembled at absolute positions, the window at positions kP less, so they agree to the
    // rounding of the positions (1e-9 of the largest entry allows it). A jump that no defect
    // reaches before or after keeps the uniform window's matrices (None).
    use railsweep_model::track::defects::Defect;
    let defects = vec![
        Defect::Layer {
            layer: railsweep_model::track::defects::Layer::CaMortar,
            start_m: 60.2,
            length_m: 1.3,
            factor: 0.0,
            damping_factor: None,
        },
        Defect::RailPad {
            fasteners: vec![110],
            factor: 0.0,
            damping_factor: None,
        },
    ];
    let (full, win) = pair_with(defects);
    // The void from 60.2 m, the pad at 71.825 m.
    let (changed, unchanged) = check_stretches(&full, &win, &|lo, hi| hi >= 60.2 && lo <= 71.825);
    assert!(
        changed > 10 && unchanged > 10,
        "{changed} jumps over defects, {unchanged} without"
    );
}

#[test]
fn over_segments_of_one_mesh_the_window_takes_the_whole_track_matrices_of_the_stretch_it_covers() {
    // CRTS II, then from 100.1 m (154 bays) on a subgrade three times as stiff, then from
    // 150.15 m (231 bays) on 40 MN/m pads: segments of one mesh ride in the window
    // (docs/model.md §7, "Defects and segments"), whose matrices after each jump are the whole
    // track's over the stretch it covers, as for defects; inside one segment they do not change.
    use railsweep_model::track::Segment;
    let base = presets::track("crts2").unwrap();
    let mut stiff = base.clone();
    stiff.subgrade.k30_n_per_m3 *= 3.0;
    let mut soft_pads = base.clone();
    soft_pads.rail_pad.stiffness_n_per_m = 4.0e7;
    let segments = [
        Segment {
            start_m: 0.0,
            track: base,
        },
        Segment {
            start_m: 100.1,
            track: stiff,
        },
        Segment {
            start_m: 150.15,
            track: soft_pads,
        },
    ];
    let (full, win) = pair_on(&|length_m| Track::new_segmented(&segments, &[], 4, length_m, 0).unwrap());
    let (changed, unchanged) = check_stretches(&full, &win, &|lo, hi| {
        // A boundary on a window's end is not inside it (the boundaries lie on the period grid).
        [100.1, 150.15].iter().any(|&x| lo + 1e-6 < x && x < hi - 1e-6)
    });
    assert!(
        changed > 10 && unchanged > 10,
        "{changed} jumps over boundaries, {unchanged} without"
    );
}

/// A time at which the window over segments of different meshes has jumped `k` times (half
/// way to its next jump).
fn time_of_slice(sys: &CoupledSystem, k: usize) -> f64 {
    let m = sys.window().unwrap();
    let s = m.slices.as_ref().unwrap();
    let next = s.start_m.get(k + 1).copied().unwrap_or(s.start_m[k] + 0.2);
    let t = (m.behind_m + 0.5 * (s.start_m[k] + next) - m.last_wheel_start_m) / m.speed_m_per_s;
    assert_eq!(m.jumps(t), k);
    t
}

#[test]
fn over_segments_of_different_meshes_a_jump_moves_the_whole_track_state_and_takes_the_stretch_matrices() {
    // CRTS II, CRTS I unit slabs from 65 m (8 slabs of 5.032 m), CRTS II again from 105.256 m
    // to 259.956 m (docs/model.md §7, "Segments of different meshes"). At every jump k → k + 1:
    // - the whole track's static state read into the window after k jumps (window DOF l holds
    //   whole-track DOF l + offset(k), away from the window's two end stations), shifted by the
    //   jump's map, is the state read after k + 1 jumps, bit for bit; the DOFs the jump starts at
    //   rest are the new front stretch, where the whole track's values are below 1e-15 m, and the
    //   idle DOFs beyond the stretch;
    // - the window's K and M after the jump equal the whole track's over the stretch it covers,
    //   and its C between the absorbing layers, to the rounding of the positions (1e-9 of the
    //   largest entry), and its idle DOFs are decoupled with unit mass and stiffness; a jump
    //   inside one segment keeps the matrices (None).
    use railsweep_integrator::AT_REST;
    use railsweep_model::track::Segment;
    let segments = [
        Segment {
            start_m: 0.0,
            track: presets::crts2(),
        },
        Segment {
            start_m: 65.0,
            track: presets::crts1(),
        },
        Segment {
            start_m: 105.256,
            track: presets::crts2(),
        },
    ];
    let (full, win) = pair_on(&|_| Track::new_segmented(&segments, &[], 4, 259.956, 0).unwrap());
    let st = static_equilibrium(&full).unwrap();
    let map = win.window().unwrap().clone();
    let sl = map
        .slices
        .clone()
        .expect("a window over segments of different meshes");
    let (o, n) = (map.first_track_dof, win.n_dof());
    assert_eq!(n, o + sl.n_dof_max);
    assert!(
        sl.n_dof.iter().any(|&d| d < sl.n_dof_max),
        "the stretches differ in size"
    );
    // Window DOFs read as the whole track's: 8 DOFs in from either end of the stretch.
    let read = |k: usize| {
        let mut v = vec![f64::NAN; n];
        v[..o].fill(0.0);
        for l in 8..sl.n_dof[k] - 8 {
            v[o + l] = st.x[o + l + sl.dof_offset[k]];
        }
        v
    };
    let max_abs = |b: &railsweep_integrator::SymBand| b.data().iter().fold(0.0f64, |a, &v| a.max(v.abs()));
    let (k_scale, c_scale, m_scale) = (
        max_abs(full.stiffness()),
        max_abs(full.damping()),
        max_abs(full.mass()),
    );
    let kd = win.stiffness().kd();
    let (mut changed, mut unchanged, mut compared) = (0, 0, 0);
    for k in 0..sl.max_jumps() {
        let (t0, t1) = (time_of_slice(&win, k), time_of_slice(&win, k + 1));
        let shift = win.dof_shift(t0, t1).expect("one jump");
        let mut shifted = read(k);
        for (i, &s) in shift.source.iter().enumerate() {
            assert!(s == AT_REST || s >= i, "k = {k}: DOF {i} from {s}");
        }
        shift.apply(&mut shifted);
        let want = read(k + 1);
        for i in o..n {
            if shift.source[i] == AT_REST {
                assert_eq!(shifted[i], 0.0, "k = {k}: DOF {i} not at rest");
                if !want[i].is_nan() {
                    assert!(
                        want[i].abs() < 1e-15,
                        "k = {k}: DOF {i} at rest, whole track {}",
                        want[i]
                    );
                }
            } else if !want[i].is_nan() && !shifted[i].is_nan() {
                assert_eq!(shifted[i].to_bits(), want[i].to_bits(), "k = {k}: DOF {i}");
                compared += 1;
            }
        }
        let Some(m) = win.matrices_after_shift(t0, t1) else {
            unchanged += 1;
            continue;
        };
        changed += 1;
        assert!(m.block_partition.is_some(), "k = {k}: no partition");
        let d = sl.dof_offset[k + 1];
        let (lo, hi) = (o + 8, o + sl.n_dof[k + 1] - 8);
        let (clo, chi) = (o + sl.clean[k + 1].0, o + sl.clean[k + 1].1);
        for i in lo..hi {
            for j in i.saturating_sub(kd).max(lo)..=i {
                let near = |a: f64, b: f64, s: f64| (a - b).abs() <= 1e-9 * s;
                let (a, b) = (m.stiffness.get(i, j), full.stiffness().get(i + d, j + d));
                assert!(near(a, b, k_scale), "k = {k}: K({i}, {j}) {a} against {b}");
                let (a, b) = (m.mass.get(i, j), full.mass().get(i + d, j + d));
                assert!(near(a, b, m_scale), "k = {k}: M({i}, {j}) {a} against {b}");
                if (clo..chi).contains(&i) && (clo..chi).contains(&j) {
                    let (a, b) = (m.damping.get(i, j), full.damping().get(i + d, j + d));
                    assert!(near(a, b, c_scale), "k = {k}: C({i}, {j}) {a} against {b}");
                }
            }
        }
        for i in o + sl.n_dof[k + 1]..n {
            assert_eq!(
                (m.mass.get(i, i), m.stiffness.get(i, i)),
                (1.0, 1.0),
                "idle DOF {i}"
            );
            for j in i.saturating_sub(kd)..i {
                assert_eq!(m.stiffness.get(i, j), 0.0, "idle DOF {i} coupled to {j}");
                assert_eq!(m.mass.get(i, j), 0.0, "idle DOF {i} coupled to {j}");
            }
        }
    }
    assert!(compared > 1000, "{compared} DOFs compared");
    assert!(
        changed > 10 && unchanged > 10,
        "{changed} jumps over boundaries, {unchanged} without"
    );
}
