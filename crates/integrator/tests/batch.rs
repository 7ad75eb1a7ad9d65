//! Lock-stepped batches against single-job Newmark runs: every lane must give its single run's
//! bits (every state at every step, the coupling forces and gaps, the recorded peaks and
//! histories, the stop reason and the Newton counts), whatever the batch size, the other lanes,
//! the lanes' step counts, failures, refills and the kernels (AVX or portable).
use crate::common;

use std::sync::atomic::{AtomicBool, Ordering};

use common::slab_track::{p0, Contact, SlabTrack, TrackSpec, WHEELS};
use railsweep_integrator::{
    lane_stride, run, run_batch, set_flush_subnormals, Advance, BatchError, BatchKey, BatchNewmark,
    BatchRunner, BlockCholesky, BlockTri, FinishedLane, HistoryRecorder, Newmark, NewtonOptions, NewtonStats,
    PeakRecorder, Probe, Recorder, RunReport, State, StateView, Stepper, StopReason, SymBand, System,
};

const DT: f64 = 1e-4;

fn spec() -> TrackSpec {
    TrackSpec {
        n_stations: 80,
        joint_every: 8,
        le: 0.625,
        lumped: false,
    }
}

fn options() -> NewtonOptions {
    NewtonOptions {
        rel_tol: 1e-10,
        max_iter: 20,
        force_scale: p0(),
    }
}

/// FNV-1a over 64-bit words.
fn mix(h: u64, w: u64) -> u64 {
    (h ^ w).wrapping_mul(0x0000_0100_0000_01b3)
}

/// The bits of everything in a state, hashed.
fn state_hash(s: &StateView<'_>) -> u64 {
    let mut h = mix(0xcbf2_9ce4_8422_2325, s.t.to_bits());
    for v in [s.x, s.v, s.a] {
        h = v.iter().fold(mix(h, v.len() as u64), |h, z| mix(h, z.to_bits()));
    }
    for v in [s.coupling_force, s.gap] {
        h = v.iter().fold(mix(h, v.len() as u64), |h, z| mix(h, z.to_bits()));
    }
    h
}

/// `(step, hash of the state)` of every recorded state: equal traces are equal states at every
/// step, bit for bit.
#[derive(Debug, Default, Clone, PartialEq)]
struct Trace(Vec<(usize, u64)>);

impl Recorder for Trace {
    fn record(&mut self, step: usize, state: &StateView<'_>) {
        self.0.push((step, state_hash(state)));
    }
}

/// The contact forces and gaps, a wheelset acceleration and two rail displacements.
#[derive(Debug, Clone, Copy)]
struct Channels {
    rail_w: usize,
}

impl Probe for Channels {
    fn n_channels(&self) -> usize {
        11
    }
    fn eval(&self, s: &StateView<'_>, out: &mut [f64]) {
        out[..4].copy_from_slice(s.coupling_force);
        out[4..8].copy_from_slice(s.gap);
        out[8] = s.a[WHEELS[0]];
        out[9] = s.x[self.rail_w];
        out[10] = s.x[self.rail_w + 2];
    }
}

type Recorders = (Trace, PeakRecorder<Channels>, HistoryRecorder<Channels>);

fn recorders(sys: &SlabTrack, n_steps: usize) -> Recorders {
    let probe = Channels {
        rail_w: sys.rail[40].0,
    };
    (
        Trace::default(),
        PeakRecorder::new(probe, 0.005, 1.0),
        HistoryRecorder::new(probe, n_steps, 7),
    )
}

/// One job: its system, initial state (not initialised) and step count.
#[derive(Debug, Clone)]
struct Job {
    sys: SlabTrack,
    start: State,
    n_steps: usize,
}

/// What a run produced.
#[derive(Debug)]
struct Outcome {
    report: RunReport,
    state: State,
    newton: NewtonStats,
    recorders: Recorders,
}

fn single(job: &Job) -> Outcome {
    let mut nm = Newmark::new(&job.sys, DT, options()).unwrap();
    let mut state = job.start.clone();
    nm.initialise(&job.sys, &mut state);
    let mut rec = recorders(&job.sys, job.n_steps);
    let report = {
        let (a, b, c) = &mut rec;
        run(&job.sys, &mut nm, &mut state, job.n_steps, &mut [a, b, c], None)
    };
    Outcome {
        report,
        state,
        newton: nm.newton_stats(),
        recorders: rec,
    }
}

fn from_lane(f: FinishedLane<SlabTrack, Recorders>) -> (SlabTrack, Outcome) {
    (
        f.system,
        Outcome {
            report: f.report,
            state: f.state,
            newton: f.newton,
            recorders: f.recorders,
        },
    )
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|z| z.to_bits()).collect()
}

/// Every output of `b` equals `a`'s, bit for bit.
fn assert_same(what: &str, a: &Outcome, b: &Outcome) {
    assert_eq!(
        format!("{:?}", a.report),
        format!("{:?}", b.report),
        "{what}: report"
    );
    assert_eq!(a.newton, b.newton, "{what}: Newton counts");
    let (ta, pa, ha) = &a.recorders;
    let (tb, pb, hb) = &b.recorders;
    assert_eq!(ta.0.len(), tb.0.len(), "{what}: number of recorded states");
    if let Some(k) = ta.0.iter().zip(&tb.0).position(|(x, y)| x != y) {
        panic!(
            "{what}: the states differ first at record {k} (step {})",
            ta.0[k].0
        );
    }
    let (sa, sb) = (&a.state, &b.state);
    assert_eq!(sa.t.to_bits(), sb.t.to_bits(), "{what}: t");
    for (name, x, y) in [
        ("x", &sa.x, &sb.x),
        ("v", &sa.v, &sb.v),
        ("a", &sa.a, &sb.a),
        ("coupling_force", &sa.coupling_force, &sb.coupling_force),
        ("gap", &sa.gap, &sb.gap),
    ] {
        assert_eq!(bits(x), bits(y), "{what}: final {name}");
    }
    assert_eq!(pa.count(), pb.count(), "{what}: peak samples");
    for ch in 0..11 {
        let peak_bits = |p: &PeakRecorder<Channels>| {
            p.peak(ch)
                .map(|q| [q.max, q.t_max, q.min, q.t_min, q.rms].map(f64::to_bits))
        };
        assert_eq!(peak_bits(pa), peak_bits(pb), "{what}: peaks of channel {ch}");
    }
    assert_eq!(ha.steps(), hb.steps(), "{what}: history steps");
    assert_eq!(bits(ha.times()), bits(hb.times()), "{what}: history times");
    for r in 0..ha.len() {
        assert_eq!(bits(ha.row(r)), bits(hb.row(r)), "{what}: history row {r}");
    }
}

/// Job `i` of a sweep: speeds from 40 to 75 m/s (the slower ones run longer: each covers
/// 5 m), roughness amplitudes, wavelengths and phases of its own (the analogue of seeds and
/// spectra), and an extra harmonic force on the slab for some. Job 1 has deep roughness, so its
/// wheels lose contact and land again.
fn job(base: &SlabTrack, i: usize) -> Job {
    let mut sys = base.clone();
    sys.speed = 40.0 + 5.0 * (i % 8) as f64;
    sys.rough_amp = [4e-5, 3e-4, 8e-5, 2e-5, 1.2e-4, 6e-5, 1e-5, 1.5e-4][i % 8];
    sys.rough_wavelength = 0.6 + 0.17 * i as f64;
    sys.rough_phase = 0.9 * i as f64;
    if i % 3 == 2 {
        sys.extra_force = Some((
            sys.rail[30].0 + 2,
            2e4 * (1.0 + i as f64),
            300.0 + 40.0 * i as f64,
        ));
    }
    if i % 4 == 1 {
        // The default range (every DOF) for some; the others declare the narrowest.
        sys.force_dofs = Some(0..sys.n_dof());
    }
    let n_steps = (5.0 / sys.speed / DT).round() as usize;
    sys.t_end = (n_steps + 1) as f64 * DT;
    let start = sys.start();
    Job { sys, start, n_steps }
}

/// Starts `j` in a free lane of `r`, with fresh recorders.
fn fill(r: &mut BatchRunner<SlabTrack, Recorders>, j: &Job) {
    r.fill(
        j.sys.clone(),
        j.start.clone(),
        j.n_steps,
        recorders(&j.sys, j.n_steps),
    )
    .unwrap();
}

fn runner(base: &SlabTrack, capacity: usize) -> BatchRunner<SlabTrack, Recorders> {
    BatchRunner::new(BatchNewmark::new(base, DT, options(), capacity).unwrap())
}

/// Runs `jobs` through a batch of `capacity` lanes (refilling as lanes finish) and checks each
/// against its single run (`reference[i]` for `jobs[i]`).
fn check_batch(
    what: &str,
    base: &SlabTrack,
    capacity: usize,
    jobs: &[Job],
    reference: &[Outcome],
    portable: bool,
) {
    let mut r = runner(base, capacity);
    r.stepper_mut().set_portable(portable);
    let input = jobs.iter().map(|j| {
        (
            j.sys.clone(),
            j.start.clone(),
            j.n_steps,
            recorders(&j.sys, j.n_steps),
        )
    });
    let done = run_batch(&mut r, input, None).unwrap_or_else(|e| panic!("{what}: {}", e.error));
    assert_eq!(done.len(), jobs.len(), "{what}");
    for f in done {
        let (sys, out) = from_lane(f);
        // The jobs differ in speed and phase: find this one.
        let i = jobs
            .iter()
            .position(|j| j.sys.speed == sys.speed && j.sys.rough_phase == sys.rough_phase)
            .unwrap();
        assert_same(&format!("{what}, job {i}"), &reference[i], &out);
    }
    // Every lane step was a step of some job: its completed steps, plus the refused or
    // non-finite last step of a job that failed.
    let failed = reference
        .iter()
        .filter(|o| o.report.stop != StopReason::Completed)
        .count();
    let total: usize = reference.iter().map(|o| o.report.steps).sum::<usize>() + failed;
    assert_eq!(r.stats().lane_steps, total as u64, "{what}: lane steps");
}

#[test]
fn every_lane_equals_its_single_run_for_any_batch_size() {
    let base = SlabTrack::new(spec());
    let jobs: Vec<Job> = (0..8).map(|i| job(&base, i)).collect();
    let reference: Vec<Outcome> = jobs.iter().map(single).collect();
    for r in &reference {
        assert_eq!(r.report.stop, StopReason::Completed);
    }
    // Job 1's wheels leave the rail and land again.
    let forces = reference[1].recorders.2.channel(0).collect::<Vec<_>>();
    let on = forces
        .iter()
        .position(|&p| p > 0.0)
        .expect("job 1 never touched the rail");
    let lost = on
        + forces[on..]
            .iter()
            .position(|&p| p == 0.0)
            .expect("job 1 never lost contact");
    assert!(
        forces[lost..].iter().any(|&p| p > 0.0),
        "job 1 never landed again"
    );
    // Newton needed different numbers of iterations in different lanes.
    assert!(reference
        .iter()
        .any(|r| r.newton.max_iterations != reference[0].newton.max_iterations));

    for k in [1, 2, 3, 4, 5, 8] {
        check_batch(
            &format!("{k} lanes, {k} jobs"),
            &base,
            k,
            &jobs[..k],
            &reference[..k],
            false,
        );
    }
    // Six jobs in eight lanes (two padding lanes), and every job through one and two lanes with
    // refills.
    check_batch("8 lanes, 6 jobs", &base, 8, &jobs[..6], &reference[..6], false);
    check_batch("1 lane, 8 jobs", &base, 1, &jobs, &reference, false);
    check_batch("3 lanes, 8 jobs", &base, 3, &jobs, &reference, false);
}

#[test]
fn the_portable_kernels_give_the_avx_bits() {
    // The single runs use the AVX copies when the CPU has them; the batches here use the
    // portable ones, so equal bits mean equal paths (on a CPU without AVX both are portable).
    let base = SlabTrack::new(spec());
    let jobs: Vec<Job> = (0..6).map(|i| job(&base, i)).collect();
    let reference: Vec<Outcome> = jobs.iter().map(single).collect();
    for k in [1, 2, 3, 4, 6] {
        check_batch(&format!("portable, {k} lanes"), &base, k, &jobs, &reference, true);
    }
}

#[test]
fn batched_kernels_equal_the_single_vector_kernels_lane_by_lane() {
    // Random block-tridiagonal matrices over partitions with every block size up to 16, for
    // 1 to 9, 12 and 16 lanes (one or two registers of four lanes per row, in one or more
    // chunks): each lane of the batched product and solve equals the single-vector result.
    let sizes = [10, 6, 6, 8, 6, 1, 16, 3, 6, 6, 2, 13, 6];
    let n: usize = sizes.iter().sum();
    let kd = sizes.windows(2).map(|w| w[0] + w[1] - 1).max().unwrap();
    let mut lcg = common::Lcg(7);
    let mut random_matrix = |dominant: bool| {
        let mut a = SymBand::zeros(n, kd);
        let blocks: Vec<usize> = sizes
            .iter()
            .enumerate()
            .flat_map(|(b, &s)| std::iter::repeat_n(b, s))
            .collect();
        for i in 0..n {
            for j in i.saturating_sub(kd)..=i {
                if blocks[i] - blocks[j] <= 1 {
                    let diag = if i == j && dominant { 4.0 * kd as f64 } else { 0.0 };
                    a.add(i, j, lcg.range(-0.5, 0.5) + diag);
                }
            }
        }
        BlockTri::from_band(&a, &sizes).unwrap()
    };
    let (a, b, s) = (random_matrix(false), random_matrix(false), random_matrix(true));
    let chol = BlockCholesky::factor(&s).unwrap();
    let mut lcg = common::Lcg(11);
    for lanes in (1..=9).chain([12, 16]) {
        let vec = |lcg: &mut common::Lcg| (0..n * lanes).map(|_| lcg.range(-1.0, 1.0)).collect::<Vec<f64>>();
        let (x, z, y0) = (vec(&mut lcg), vec(&mut lcg), vec(&mut lcg));
        let lane = |v: &[f64], l: usize| (0..n).map(|i| v[i * lanes + l]).collect::<Vec<f64>>();
        let mut y = y0.clone();
        BlockTri::fused_mul_vec_add_batch(0.7, &a, &x, &b, &z, &mut y, lanes);
        let mut sol = y0.clone();
        chol.solve_in_place_batch(&mut sol, lanes);
        for l in 0..lanes {
            let mut yl = lane(&y0, l);
            BlockTri::fused_mul_vec_add(0.7, &a, &lane(&x, l), &b, &lane(&z, l), &mut yl);
            assert_eq!(bits(&yl), bits(&lane(&y, l)), "product, {lanes} lanes, lane {l}");
            let mut sl = lane(&y0, l);
            chol.solve_in_place(&mut sl);
            assert_eq!(bits(&sl), bits(&lane(&sol, l)), "solve, {lanes} lanes, lane {l}");
        }
    }
}

#[test]
fn a_failing_lane_stops_alone_with_its_single_run_reason() {
    let base = SlabTrack::new(spec());
    let mut jobs: Vec<Job> = (0..5).map(|i| job(&base, i)).collect();
    // Job 0: a NaN force on a slab DOF from t = 0.02 s; job 3: a discontinuous contact law,
    // on which Newton fails when a wheel leaves the rail.
    jobs[0].sys.nan_after = Some((0.02, base.rail[50].0 + 2));
    jobs[3].sys.contact = Contact::Step { p0: p0() };
    jobs[3].sys.rough_amp = 3e-4;
    let reference: Vec<Outcome> = jobs.iter().map(single).collect();
    assert!(
        matches!(reference[0].report.stop, StopReason::NonFinite { .. }),
        "{:?}",
        reference[0].report
    );
    assert!(
        matches!(reference[3].report.stop, StopReason::CouplingNotConverged { .. }),
        "{:?}",
        reference[3].report
    );
    for i in [1, 2, 4] {
        assert_eq!(reference[i].report.stop, StopReason::Completed);
    }
    for k in [2, 4, 5] {
        check_batch(
            &format!("failures, {k} lanes"),
            &base,
            k,
            &jobs,
            &reference,
            false,
        );
    }
    check_batch("failures, portable", &base, 4, &jobs, &reference, true);
}

#[test]
fn a_lane_whose_p_overflows_equals_its_single_run() {
    // Job 2 starts with DOF 0 (the car body) displaced by 1e300 m: its state is finite, but
    // p = 4/dt² x + 4/dt v + a overflows to +∞ there, and its first step ends non-finite. The
    // fused pass takes the dense strips for the blocks that read such rows of p (products over
    // the non-zeros alone would not make NaN of the zeros' terms; the unit test of the fused
    // pass in batch.rs shows the difference); the run must equal its single run.
    let base = SlabTrack::new(spec());
    let mut jobs: Vec<Job> = (0..8).map(|i| job(&base, i)).collect();
    jobs[2].start.x[0] = 1e300;
    let reference: Vec<Outcome> = jobs.iter().map(single).collect();
    assert!(
        matches!(reference[2].report.stop, StopReason::NonFinite { t, .. } if t == DT),
        "{:?}",
        reference[2].report
    );
    for k in [4, 8] {
        check_batch(
            &format!("an overflowing p, {k} lanes"),
            &base,
            k,
            &jobs,
            &reference,
            false,
        );
    }
}

#[test]
fn refilled_lanes_and_restarts_equal_their_single_runs() {
    let base = SlabTrack::new(spec());
    let mut jobs: Vec<Job> = (0..7).map(|i| job(&base, i)).collect();
    // Job 4 restarts at t = 0.05 s with the vehicle moving; job 6 is a single step; job 5 none.
    jobs[4].start.t = 0.05;
    jobs[4].start.v[0] = 0.01;
    jobs[4].start.v[WHEELS[2]] = -0.02;
    jobs[4].sys.t_end += 0.05;
    jobs[5].n_steps = 0;
    jobs[6].n_steps = 1;
    let reference: Vec<Outcome> = jobs.iter().map(single).collect();
    check_batch("refills, 2 lanes", &base, 2, &jobs, &reference, false);
    check_batch("refills, 4 lanes", &base, 4, &jobs, &reference, false);

    // By hand: refill a lane the moment its job ends, into a batch that keeps running.
    let mut r = runner(&base, 3);
    let mut queue: Vec<usize> = (0..7).rev().collect();
    for _ in 0..3 {
        let i = queue.pop().unwrap();
        fill(&mut r, &jobs[i]);
    }
    let mut seen = 0;
    while r.advance(None) == Advance::Finished {
        while let Some(f) = r.take_finished() {
            let (sys, out) = from_lane(f);
            let i = jobs
                .iter()
                .position(|j| j.sys.speed == sys.speed && j.sys.rough_phase == sys.rough_phase)
                .unwrap();
            assert_same(&format!("hand refill, job {i}"), &reference[i], &out);
            seen += 1;
            if let Some(i) = queue.pop() {
                fill(&mut r, &jobs[i]);
                assert!(r.running() >= 1);
            }
        }
    }
    assert_eq!(seen, 7);
    assert_eq!((r.running(), r.free()), (0, 3));
}

#[test]
fn lanes_keep_their_states_when_the_batch_shrinks_and_grows_again() {
    // Four lanes: three jobs (stride 4), the shortest ends and the batch steps two lanes (the
    // states re-interleaved with stride 2), the next ends, then three new jobs fill lanes 1..=3
    // (stride 4 again) beside the first job, which has kept running throughout.
    let base = SlabTrack::new(spec());
    let mut jobs: Vec<Job> = (0..6).map(|i| job(&base, i)).collect();
    let lengths = [400, 60, 120, 150, 90, 200];
    for (j, &n) in jobs.iter_mut().zip(&lengths) {
        j.n_steps = n;
        j.sys.t_end = (n + 1) as f64 * DT;
    }
    let reference: Vec<Outcome> = jobs.iter().map(single).collect();
    let mut r = runner(&base, 4);
    for j in &jobs[..3] {
        fill(&mut r, j);
    }
    let mut done = Vec::new();
    let take = |r: &mut BatchRunner<SlabTrack, Recorders>, done: &mut Vec<(SlabTrack, Outcome)>| {
        assert_eq!(r.advance(None), Advance::Finished);
        while let Some(f) = r.take_finished() {
            done.push(from_lane(f));
        }
    };
    take(&mut r, &mut done);
    assert_eq!((done.len(), r.running()), (1, 2));
    take(&mut r, &mut done);
    assert_eq!((done.len(), r.running()), (2, 1));
    for j in &jobs[3..] {
        fill(&mut r, j);
    }
    assert_eq!(r.running(), 4);
    while r.advance(None) == Advance::Finished {
        while let Some(f) = r.take_finished() {
            done.push(from_lane(f));
        }
    }
    assert_eq!(done.len(), 6);
    for (sys, out) in &done {
        let i = jobs
            .iter()
            .position(|j| j.sys.speed == sys.speed && j.sys.rough_phase == sys.rough_phase)
            .unwrap();
        assert_same(&format!("shrink and grow, job {i}"), &reference[i], out);
    }
}

#[test]
fn cancellation_stops_every_running_lane_after_a_whole_step() {
    /// Raises the flag when it records step `at`.
    struct Raise<'a>(&'a AtomicBool, usize);
    impl Recorder for Raise<'_> {
        fn record(&mut self, step: usize, _state: &StateView<'_>) {
            if step == self.1 {
                self.0.store(true, Ordering::Relaxed);
            }
        }
    }
    let base = SlabTrack::new(spec());
    let jobs: Vec<Job> = (0..3).map(|i| job(&base, i)).collect();
    let flag = AtomicBool::new(false);
    let mut r: BatchRunner<&SlabTrack, (Trace, Option<Raise>)> =
        BatchRunner::new(BatchNewmark::new(&base, DT, options(), 3).unwrap());
    for (i, j) in jobs.iter().enumerate() {
        if i < 2 {
            let raise = (i == 0).then_some(Raise(&flag, 100));
            r.fill(&j.sys, j.start.clone(), j.n_steps, (Trace::default(), raise))
                .unwrap();
        }
    }
    // A third lane runs a job of 40 steps, then job 2 takes its place: 40 steps behind.
    let mut short = jobs[2].clone();
    short.n_steps = 40;
    r.fill(&short.sys, short.start.clone(), 40, (Trace::default(), None))
        .unwrap();
    assert_eq!(r.advance(Some(&flag)), Advance::Finished);
    let f = r.take_finished().unwrap();
    assert_eq!(
        f.report,
        RunReport {
            stop: StopReason::Completed,
            steps: 40
        }
    );
    r.fill(
        &jobs[2].sys,
        jobs[2].start.clone(),
        jobs[2].n_steps,
        (Trace::default(), None),
    )
    .unwrap();
    assert_eq!(r.advance(Some(&flag)), Advance::Finished);
    let mut stopped = Vec::new();
    while let Some(f) = r.take_finished() {
        assert_eq!(f.report.stop, StopReason::Cancelled);
        stopped.push(f);
    }
    assert_eq!(stopped.len(), 3);
    assert_eq!(r.advance(Some(&flag)), Advance::Idle);
    // Lane 0 raised the flag at its step 100: every lane stopped before its next step, lanes 0
    // and 1 after 100 steps, job 2 after 60, each in its single run's state after that many.
    for f in stopped {
        let i = jobs.iter().position(|j| j.sys.speed == f.system.speed).unwrap();
        let expected = if i == 2 { 60 } else { 100 };
        assert_eq!(f.report.steps, expected, "job {i}");
        let mut j = jobs[i].clone();
        j.n_steps = expected;
        let reference = single(&j);
        assert_eq!(reference.recorders.0, f.recorders.0, "job {i}: states");
        assert_eq!(
            state_hash(&reference.state.view()),
            state_hash(&f.state.view()),
            "job {i}: final state"
        );
    }
}

#[test]
fn incompatible_systems_are_refused_with_the_part_that_differs() {
    let base = SlabTrack::new(spec());
    let opts = options();
    let key = BatchKey::new(&base, DT, &opts);
    assert_eq!(key, BatchKey::new(&base.clone(), DT, &opts));
    // Speeds, roughness and forces are not part of the key.
    assert_eq!(key, BatchKey::new(&job(&base, 5).sys, DT, &opts));
    let mut r = runner(&base, 2);
    let one_ulp = |a: &SymBand, i: usize, j: usize| {
        let mut b = a.clone();
        let v = b.get(i, j);
        b.add(i, j, f64::from_bits(v.to_bits() + 1) - v);
        b
    };
    let mut cases: Vec<(SlabTrack, &str)> = Vec::new();
    let mut s = base.clone();
    s.k = one_ulp(&s.k, 200, 199);
    cases.push((s, "the stiffness matrix"));
    let mut s = base.clone();
    s.m = one_ulp(&s.m, 30, 30);
    cases.push((s, "the mass matrix"));
    let mut s = base.clone();
    s.c = one_ulp(&s.c, 3, 2);
    cases.push((s, "the damping matrix"));
    let mut s = base.clone();
    // Two stations per block: the matrices are still block tridiagonal, the partition differs.
    let merged: Vec<usize> = std::iter::once(s.partition[0])
        .chain(s.partition[1..].chunks(2).map(|p| p.iter().sum()))
        .collect();
    s.partition = merged;
    cases.push((s, "the block partition"));
    let mut longer = spec();
    longer.n_stations += 1;
    cases.push((SlabTrack::new(longer), "the number of DOFs"));
    for (sys, what) in cases {
        let start = sys.start();
        let e = r.fill(sys, start, 10, recorders(&base, 10)).unwrap_err();
        assert_eq!(e.error, BatchError::Incompatible { what }, "{}", e.error);
    }
    // External force DOFs beyond the system's, or a reversed range.
    let n = base.n_dof();
    for (start, end) in [(0, n + 1), (5, 3)] {
        let mut s = base.clone();
        s.force_dofs = Some(start..end);
        let x0 = s.start();
        let e = r.fill(s, x0, 10, recorders(&base, 10)).unwrap_err();
        assert_eq!(e.error, BatchError::ForceDofs { start, end, n_dof: n });
        assert!(
            e.error.to_string().contains(&format!("{start}..{end}")),
            "{}",
            e.error
        );
    }
    // dt and the options are part of the key.
    assert_eq!(
        key.first_difference(&BatchKey::new(&base, 2.0 * DT, &opts)),
        Some("dt or the Newton options")
    );
    let mut other = opts;
    other.max_iter += 1;
    assert_eq!(
        key.first_difference(&BatchKey::new(&base, DT, &other)),
        Some("dt or the Newton options")
    );
    // A full batch refuses a compatible job and hands it back.
    for i in 0..2 {
        let j = job(&base, i);
        r.fill(j.sys, j.start, j.n_steps, recorders(&base, j.n_steps))
            .unwrap();
    }
    let j = job(&base, 2);
    let e = r
        .fill(j.sys.clone(), j.start, 5, recorders(&base, 5))
        .unwrap_err();
    assert_eq!(e.error, BatchError::Full { capacity: 2 });
    assert_eq!(e.system.speed, j.sys.speed);
    // No partition, and lane counts outside 1..=64.
    let mut plain = common::chain(12, 1.0, 100.0, true);
    assert_eq!(
        BatchNewmark::new(&plain, DT, opts, 2).unwrap_err(),
        BatchError::NoBlockPartition
    );
    plain.partition = Some(vec![3; 4]);
    assert!(BatchNewmark::new(&plain, DT, opts, 2).is_ok());
    for k in [0, 65] {
        assert_eq!(
            BatchNewmark::new(&base, DT, opts, k).unwrap_err(),
            BatchError::LaneCount {
                requested: k,
                max: 64
            }
        );
    }
    assert_eq!(lane_stride(3), 4);
    assert_eq!(lane_stride(2), 2);
    assert_eq!(lane_stride(9), 12);
}

/// Runs `jobs` singly and through a batch of two lanes on a new thread with the subnormal mode
/// `flush`; returns the single outcomes, the batch's (with each job's speed) and the number of
/// subnormal entries in x, v, a after the first 150 steps of job 0.
fn in_mode(flush: bool, base: &SlabTrack, jobs: &[Job]) -> (Vec<Outcome>, Vec<(f64, Outcome)>, usize) {
    let (base, jobs) = (base.clone(), jobs.to_vec());
    std::thread::spawn(move || {
        // SAFETY: this thread runs only the integrator's steppers, drivers and recorders.
        unsafe { set_flush_subnormals(flush) };
        let singles: Vec<Outcome> = jobs.iter().map(single).collect();
        let early = single(&Job {
            n_steps: 150,
            ..jobs[0].clone()
        });
        let subnormals = [&early.state.x, &early.state.v, &early.state.a]
            .into_iter()
            .flat_map(|v| v.iter())
            .filter(|z| z.is_subnormal())
            .count();
        let mut r = runner(&base, 2);
        let input = jobs.iter().map(|j| {
            (
                j.sys.clone(),
                j.start.clone(),
                j.n_steps,
                recorders(&j.sys, j.n_steps),
            )
        });
        let batch = run_batch(&mut r, input, None)
            .unwrap_or_else(|e| panic!("{}", e.error))
            .into_iter()
            .map(|f| {
                let (sys, out) = from_lane(f);
                (sys.speed, out)
            })
            .collect();
        (singles, batch, subnormals)
    })
    .join()
    .unwrap()
}

/// In each mode the batch equals the single runs bit for bit.
fn assert_batch_matches(mode: &str, jobs: &[Job], singles: &[Outcome], batch: &[(f64, Outcome)]) {
    for (i, j) in jobs.iter().enumerate() {
        let lane = batch.iter().position(|(speed, _)| *speed == j.sys.speed).unwrap();
        assert_same(&format!("{mode}, job {i}"), &singles[i], &batch[lane].1);
    }
}

#[test]
fn flushing_subnormals_changes_nothing_on_a_short_track() {
    // The 50 m test track's response never decays into the subnormal range: with the mode on
    // every bit of every state, force, peak and history is unchanged.
    let base = SlabTrack::new(spec());
    let jobs: Vec<Job> = (0..3).map(|i| job(&base, i)).collect();
    let (plain, plain_batch, n_sub) = in_mode(false, &base, &jobs);
    let (flushed, flushed_batch, _) = in_mode(true, &base, &jobs);
    assert_eq!(n_sub, 0);
    assert_batch_matches("plain", &jobs, &plain, &plain_batch);
    assert_batch_matches("flushed", &jobs, &flushed, &flushed_batch);
    for i in 0..jobs.len() {
        assert_same(&format!("flushed against plain, job {i}"), &plain[i], &flushed[i]);
    }
}

#[test]
fn flushing_subnormals_changes_a_long_run_by_rounding_only() {
    // A track of 500 m, about as long as the real one: its response decays away from the wheels
    // by about 1e-16 every 30 m, so the far field passes through the subnormal range inside the
    // track. Without the mode the states hold subnormal numbers, with it none. The flushed
    // far field changes last bits, which spread like rounding differences (and reach the wheels
    // after ≈ 800 steps); every recorded value and peak stays within rounding noise of the plain
    // run. Batch and single agree bit for bit in both modes.
    let long = TrackSpec {
        n_stations: 800,
        ..spec()
    };
    let base = SlabTrack::new(long);
    let jobs: Vec<Job> = (0..2)
        .map(|i| {
            let mut j = job(&base, i);
            j.n_steps = 1500;
            j.sys.t_end = 0.16;
            j
        })
        .collect();
    let (plain, plain_batch, n_sub) = in_mode(false, &base, &jobs);
    let (flushed, flushed_batch, n_sub_flushed) = in_mode(true, &base, &jobs);
    eprintln!("subnormal entries after 150 steps: {n_sub} without the mode, {n_sub_flushed} with it");
    assert!(n_sub > 0, "the test track never reached the subnormal range");
    assert_eq!(n_sub_flushed, 0);
    assert_batch_matches("plain", &jobs, &plain, &plain_batch);
    assert_batch_matches("flushed", &jobs, &flushed, &flushed_batch);
    let max_abs = |v: &[f64]| v.iter().fold(0.0_f64, |m, z| m.max(z.abs()));
    for i in 0..jobs.len() {
        let (a, b) = (&plain[i], &flushed[i]);
        assert_eq!(a.report, b.report);
        let (_, pa, ha) = &a.recorders;
        let (_, pb, hb) = &b.recorders;
        // Forces within 1e-9 of the wheel load, displacements and accelerations within 1e-9 of
        // their channel's largest value (rounding noise is ≈ 1e-11 here).
        let scale: Vec<f64> = (0..11)
            .map(|ch| {
                if ch < 4 {
                    p0()
                } else {
                    max_abs(&ha.channel(ch).collect::<Vec<_>>())
                }
            })
            .collect();
        let mut worst = 0.0_f64;
        for (ch, &scale_ch) in scale.iter().enumerate() {
            let (p, q) = (pa.peak(ch).unwrap(), pb.peak(ch).unwrap());
            for (u, w) in [(p.max, q.max), (p.min, q.min), (p.rms, q.rms)] {
                let d = (u - w).abs() / scale_ch;
                worst = worst.max(d);
                assert!(d <= 1e-9, "job {i}, channel {ch}: peak {u:e} against {w:e}");
            }
        }
        for r in 0..ha.len() {
            for (ch, &scale_ch) in scale.iter().enumerate() {
                let d = (ha.row(r)[ch] - hb.row(r)[ch]).abs() / scale_ch;
                worst = worst.max(d);
                assert!(d <= 1e-9, "job {i}, row {r}, channel {ch}");
            }
        }
        // The final x within 1e-9 of its largest entry; v and a follow from x differences
        // through the factors 2/dt and 4/dt² of the update.
        let x_scale = max_abs(&a.state.x);
        let mut differing = 0;
        let mut worst_x = 0.0_f64;
        for (name, x, y, gain) in [
            ("x", &a.state.x, &b.state.x, 1.0),
            ("v", &a.state.v, &b.state.v, 2.0 / DT),
            ("a", &a.state.a, &b.state.a, 4.0 / (DT * DT)),
        ] {
            for (p, q) in x.iter().zip(y.iter()) {
                differing += usize::from(p.to_bits() != q.to_bits());
                let d = (p - q).abs() / (gain * x_scale);
                worst_x = worst_x.max(d);
                assert!(d <= 1e-9, "job {i}, {name}: {p:e} against {q:e}");
            }
        }
        eprintln!(
            "job {i}: {differing} entries of the final x, v, a differ (by ≤ {worst_x:.1e} of max|x| after the \
             update's factors); recorded values within {worst:.1e} of their scale"
        );
    }
}
