//! `Newmark::reuse`: a stepper built from the one of another system must give the bits of
//! `Newmark::new` for the new system (every state at every step, the Newton counts, the cached
//! columns) — when the matrices are the same (factors and columns kept, missing columns added)
//! and when they differ (rebuilt).
use crate::common;

use common::slab_track::{p0, SlabTrack, TrackSpec};
use common::{layered_track, simulate, Coupling, Law, Path, TestSystem};
use railsweep_integrator::{run, Newmark, NewtonOptions, Recorder, StateView, Stepper, System};

const DT: f64 = 1e-4;

fn options() -> NewtonOptions {
    NewtonOptions {
        rel_tol: 1e-10,
        max_iter: 20,
        force_scale: p0(),
    }
}

/// Every state's bits, step by step.
#[derive(Default, PartialEq, Debug)]
struct Trace(Vec<Vec<u64>>);

impl Recorder for Trace {
    fn record(&mut self, _step: usize, s: &StateView<'_>) {
        let mut row = vec![s.t.to_bits()];
        for v in [&s.x, &s.v, &s.a] {
            row.extend(v.iter().map(f64::to_bits));
        }
        for v in [s.coupling_force, s.gap] {
            row.extend(v.iter().map(|z| z.to_bits()));
        }
        self.0.push(row);
    }
}

/// Runs `sys` for `n_steps` with `nm`; the trace and the Newton statistics.
fn run_slab(sys: &SlabTrack, nm: &mut Newmark, n_steps: usize) -> (Trace, String) {
    let mut state = sys.start();
    nm.initialise(sys, &mut state);
    let mut trace = Trace::default();
    let report = run(sys, nm, &mut state, n_steps, &mut [&mut trace], None);
    (trace, format!("{report:?} {:?}", nm.newton_stats()))
}

/// The cached columns of every coupling DOF of `sys`.
fn columns<S: System>(nm: &Newmark, sys: &S) -> Vec<Option<railsweep_integrator::SparseColumn>> {
    sys.coupling_dofs()
        .into_iter()
        .map(|d| nm.compliance_column(d).cloned())
        .collect()
}

/// A job on the slab track: speed, roughness, an extra force, and a run of `length_m`.
fn slab_job(base: &SlabTrack, i: usize, length_m: f64) -> (SlabTrack, usize) {
    let mut sys = base.clone();
    sys.speed = 40.0 + 5.0 * i as f64;
    sys.rough_amp = [4e-5, 3e-4, 8e-5, 2e-5][i % 4];
    sys.rough_wavelength = 0.6 + 0.17 * i as f64;
    sys.rough_phase = 0.9 * i as f64;
    if i % 2 == 1 {
        sys.extra_force = Some((
            sys.rail[30].0 + 2,
            2e4 * (1.0 + i as f64),
            300.0 + 40.0 * i as f64,
        ));
    }
    let n_steps = (length_m / sys.speed / DT).round() as usize;
    sys.t_end = (n_steps + 1) as f64 * DT;
    (sys, n_steps)
}

#[test]
fn a_reused_stepper_gives_the_bits_of_a_new_one() {
    let base = SlabTrack::new(TrackSpec {
        n_stations: 80,
        joint_every: 8,
        le: 0.625,
        lumped: false,
    });
    let mut stiffer = base.clone();
    // One ulp in one stiffness entry: other matrices, so the stepper is rebuilt.
    let v = stiffer.k.get(200, 199);
    stiffer.k.add(200, 199, f64::from_bits(v.to_bits() + 1) - v);
    let jobs = [
        slab_job(&base, 0, 3.0),
        slab_job(&base, 1, 3.0),
        // A longer run crosses rail elements whose columns are not cached yet.
        slab_job(&base, 2, 9.0),
        slab_job(&stiffer, 3, 3.0),
        slab_job(&base, 1, 9.0),
    ];
    let mut previous: Option<Newmark> = None;
    let mut added = 0;
    for (k, (sys, n_steps)) in jobs.iter().enumerate() {
        let mut fresh = Newmark::new(sys, DT, options()).unwrap();
        let mut reused = match previous.take() {
            None => Newmark::new(sys, DT, options()).unwrap(),
            Some(p) => {
                added += columns(&p, sys).iter().filter(|c| c.is_none()).count();
                p.reuse(sys, DT, options()).unwrap()
            }
        };
        assert_eq!(columns(&reused, sys), columns(&fresh, sys), "job {k}: columns");
        assert!(columns(&reused, sys).iter().all(Option::is_some), "job {k}");
        let (a, b) = (
            run_slab(sys, &mut reused, *n_steps),
            run_slab(sys, &mut fresh, *n_steps),
        );
        assert!(
            a.1.contains("Completed") && a.0 .0.len() > *n_steps,
            "job {k}: {}",
            a.1
        );
        assert_eq!(a, b, "job {k}: states");
        previous = Some(reused);
    }
    // Job 2 needs new columns after jobs 0 and 1, job 3 (other matrices) all of its own, and
    // job 4 new ones again after job 3.
    assert!(
        added > 0,
        "no job needed new columns: the test checks nothing of that path"
    );
}

/// The layered track on band operators (no block partition), the wheel riding over `nodes`.
fn banded(nodes: usize, speed: f64) -> TestSystem {
    let (mut sys, rail) = layered_track(48, 7);
    sys.partition = None;
    let force_scale: f64 = 2300.0 * 9.81;
    sys.couplings.push(Coupling {
        law: Law::Hertz {
            g_const: 1e-4 / force_scale.powf(2.0 / 3.0),
        },
        path: Path::MovingOver {
            mass: 1,
            nodes: rail[..nodes].to_vec(),
            s0: 6.0,
            speed,
            rough_amp: 1.5e-4,
            rough_k: 15.0,
        },
    });
    sys
}

#[test]
fn a_reused_stepper_on_band_operators_gives_the_bits_of_a_new_one() {
    let opts = NewtonOptions {
        rel_tol: 1e-12,
        max_iter: 30,
        force_scale: 2300.0 * 9.81,
    };
    let dt = 1e-4;
    let n = banded(20, 40.0).n_dof();
    let (x0, v0) = (vec![0.0; n], vec![0.0; n]);
    let first = banded(20, 40.0);
    let mut nm = Newmark::new(&first, dt, opts).unwrap();
    simulate(&first, &mut nm, &x0, &v0, 2000, 1);
    // More rail nodes: their columns are added to the ones of the first run.
    let second = banded(44, 60.0);
    assert!(columns(&nm, &second).iter().any(Option::is_none));
    let mut reused = nm.reuse(&second, dt, opts).unwrap();
    let mut fresh = Newmark::new(&second, dt, opts).unwrap();
    assert_eq!(columns(&reused, &second), columns(&fresh, &second));
    let a = simulate(&second, &mut reused, &x0, &v0, 5000, 1);
    let b = simulate(&second, &mut fresh, &x0, &v0, 5000, 1);
    let bits = |r: &common::Run| -> Vec<u64> { r.rows.iter().flatten().map(|v| v.to_bits()).collect() };
    assert!(!a.rows.is_empty());
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(format!("{:?}", a.report), format!("{:?}", b.report));
    assert_eq!(reused.newton_stats(), fresh.newton_stats());
    // Another dt is another effective matrix: rebuilt, the bits of a new stepper.
    let mut other_dt = reused.reuse(&second, 2.0 * dt, opts).unwrap();
    let mut fresh = Newmark::new(&second, 2.0 * dt, opts).unwrap();
    assert_eq!(
        bits(&simulate(&second, &mut other_dt, &x0, &v0, 500, 1)),
        bits(&simulate(&second, &mut fresh, &x0, &v0, 500, 1))
    );
}
