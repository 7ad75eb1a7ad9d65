//! The vibration, comfort and running-safety analysis of one job (docs/vibration.md §15): the
//! observation sections, the records cut from the full-rate signals, and the reduction of
//! those records to summary columns and a spectra table with the functions of
//! `railsweep_model::vibration`.

use railsweep_integrator::HistoryRecorder;
use railsweep_model::coupled::{CoupledSystem, RunTimes};
use railsweep_model::filter::lowpass_zero_phase;
use railsweep_model::params::SlabKind;
use railsweep_model::response::{
    ch, SectionDofs, VibrationProbe, CHANNELS, TRAIN_CAR_CHANNELS, VIBRATION_SECTION_CHANNELS,
    VIBRATION_VEHICLE_CHANNELS,
};
use railsweep_model::vibration::{
    check, comfort_grade, gb_t_5599_ride_grade, limit_set, percentile_peak, sperling_vertical,
    third_octave_levels, weighted_rms, welch_psd, Band, LevelOptions, RunningMeasures, SperlingOptions,
    Verdict, WelchOptions, ISO_2631_1985_Z, JGJ_T_170_2009_Z, WK,
};

use crate::job::outcome::{JobFailure, Spectra, SpectrumKind, SpectrumRow};
use crate::job::schema::{car_column, history_column_name, level_column, Summary, LEVEL_LAYERS};
use crate::job::spec::{JobSpec, LevelRecord, SectionName, SectionSpec};
use crate::job::validate::highest_band;

/// Cut-off of the low-pass applied to the car-body floor acceleration before its percentile
/// peak is checked against a limit set (docs/vibration.md §15).
pub const CARBODY_CHECK_LOWPASS_HZ: f64 = 10.0;

/// The default sections of a job's track: fastener and midspan, and on unit slabs also a slab
/// end and a slab middle.
pub fn default_sections(slab: SlabKind) -> Vec<SectionSpec> {
    let mut names = vec![SectionName::Fastener, SectionName::Midspan];
    if slab == SlabKind::Unit {
        names.extend([SectionName::SlabEnd, SectionName::SlabMid]);
    }
    names
        .into_iter()
        .map(|name| SectionSpec { name, x_m: None })
        .collect()
}

/// One resolved observation section.
#[derive(Debug, Clone, Copy)]
pub struct Section {
    /// Which section.
    pub name: SectionName,
    /// The track DOFs at its mesh station.
    pub dofs: SectionDofs,
}

/// The sections of a job on its system: each at the mesh station nearest its position. A
/// position off the track is refused naming the field, the value and the allowed range.
pub fn resolve_sections(spec: &JobSpec, sys: &CoupledSystem) -> Result<Vec<Section>, JobFailure> {
    // Absolute positions, on the whole track (also when a moving window is solved); the
    // structure is that of the segment holding mid-track.
    let track = sys.geometry();
    let length = track.length_m();
    let obs = track.observation_fastener();
    let mid = 0.5 * length;
    let here = &track.segment_at(mid).params;
    let period = here.period_m();
    let x0 = track.segment_at(mid).start_m;
    let list = spec
        .vibration
        .sections
        .clone()
        .unwrap_or_else(|| default_sections(here.slab.kind));
    let mut out = Vec::new();
    for (i, s) in list.iter().enumerate() {
        let unit = here.slab.kind == SlabKind::Unit;
        let station = match (s.name, s.x_m) {
            (_, Some(x)) => {
                if !(0.0..=length).contains(&x) {
                    return Err(JobFailure::input(format!(
                        "vibration.sections[{i}].x_m = {x}: allowed a position on the track, 0 to {length} m"
                    )));
                }
                SectionDofs::nearest_station(sys, x)
            }
            (SectionName::Fastener, None) => track.fastener_station(obs),
            (SectionName::Midspan, None) => {
                SectionDofs::nearest_station(sys, track.fastener_x(obs) + 0.5 * track.fastener_segment(obs).params.fastener_spacing_m)
            }
            (SectionName::SlabEnd | SectionName::SlabMid, None) if !unit => {
                return Err(JobFailure::input(format!(
                    "vibration.sections[{i}].name = {}: allowed on unit slabs (track.slab.kind = unit) or with an x_m",
                    s.name.as_str()
                )))
            }
            // Slabs are laid from the start of their segment (0 on a uniform track).
            (SectionName::SlabEnd, None) => {
                SectionDofs::nearest_station(sys, x0 + ((mid - x0) / period).round() * period)
            }
            (SectionName::SlabMid, None) => {
                SectionDofs::nearest_station(sys, x0 + (((mid - x0) / period).floor() + 0.5) * period)
            }
        };
        let dofs = SectionDofs::at_station(sys, station);
        out.push(Section { name: s.name, dofs });
    }
    Ok(out)
}

/// The probe that records the analysis's full-rate signals (every car's, for a train).
pub fn probe(sections: &[Section], sys: &CoupledSystem) -> VibrationProbe {
    VibrationProbe {
        n_cars: sys.n_cars(),
        sections: sections.iter().map(|s| s.dofs).collect(),
        train_channels: sys.n_cars() > 1,
        window: sys.window().cloned(),
    }
}

fn abs_max(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn max(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// What the analysis needs besides the recorder.
pub struct Context<'a> {
    /// The job.
    pub spec: &'a JobSpec,
    /// The coupled vehicle–track system it ran on.
    pub sys: &'a CoupledSystem,
    /// The run's time layout (steps, the evaluation window).
    pub times: &'a RunTimes,
    /// The resolved observation sections.
    pub sections: &'a [Section],
    /// The evaluation window with the runner's half-step slack, s.
    pub t_open: f64,
    /// The close of the evaluation window, with the same slack, s.
    pub t_close: f64,
}

fn input(e: impl std::fmt::Display) -> JobFailure {
    JobFailure::input(format!("vibration: {e}"))
}

/// Reduces the full-rate records to the summary columns of docs/vibration.md §15 and the
/// spectra table.
pub fn analyse(
    cx: &Context,
    rec: &HistoryRecorder<VibrationProbe>,
    s: &mut Summary,
) -> Result<Spectra, JobFailure> {
    let spec = cx.spec;
    let dt = spec.dt_s;
    let fs = 1.0 / dt;
    let v = &spec.vibration;
    let t = rec.times();
    let rows: Vec<usize> = (0..t.len())
        .filter(|&r| t[r] >= cx.t_open && t[r] <= cx.t_close)
        .collect();
    let (open, close) = (rows[0], rows[rows.len() - 1] + 1);
    let channel = |c: usize| -> Vec<f64> { rec.channel(c).collect() };
    let top = highest_band(spec).map_err(|e| input(format!("highest_band_hz: {e}")))?;
    let level_options = LevelOptions {
        reference_m_s2: v.reference_m_s2,
        lowest: None,
        highest: Some(top),
    };

    // The level records: one length for every section, so that every section resolves the
    // same bands.
    let speed = cx.sys.speed_m_per_s();
    let n_cars = cx.sys.n_cars();
    let last_wheel = cx.times.wheel_start_m.len() - 1;
    // The car-body centre of a single vehicle; the middle of a train.
    let centre0 = 0.5 * (cx.times.wheel_start_m[0] + cx.times.wheel_start_m[last_wheel]);
    let passage_row = |x: f64| ((x - centre0) / speed / dt).round() as usize;
    // Passage: each section's record centred on its passage, the longest common length that
    // fits inside the window; when that is less than half the window (a section passed near
    // or outside its ends), the whole window (docs/vibration.md §15).
    let passage = (v.record == LevelRecord::Passage)
        .then(|| {
            let half = cx
                .sections
                .iter()
                .map(|sec| {
                    let c = passage_row(sec.dofs.x_m).clamp(open, close);
                    (c - open).min(close - c)
                })
                .min()
                .unwrap_or(0);
            (4 * half >= close - open).then(|| {
                cx.sections
                    .iter()
                    .map(|sec| {
                        let c = passage_row(sec.dofs.x_m).clamp(open, close);
                        (c - half, c + half)
                    })
                    .collect::<Vec<_>>()
            })
        })
        .flatten();
    let record_kind = if passage.is_some() { "passage" } else { "window" };
    let records = passage.unwrap_or_else(|| cx.sections.iter().map(|_| (open, close)).collect());
    let record_len = records.first().map_or(0, |r| r.1 - r.0);
    // A record too short to resolve any band up to the highest has no levels (nulls).
    let levels_resolved = railsweep_model::vibration::lowest_resolved_band(record_len as f64 * dt)
        .is_ok_and(|lowest| lowest <= top);

    let mut spectra = Spectra::default();
    let mut psd_rows = |section: &'static str,
                        name: String,
                        x: &[f64],
                        factor: f64,
                        f_max: f64|
     -> Result<usize, JobFailure> {
        let opts = WelchOptions::default_for(x.len());
        let psd = welch_psd(x, dt, &opts).map_err(input)?;
        for (k, &p) in psd.psd.iter().enumerate() {
            let f = psd.frequency_hz(k);
            if f > f_max {
                break;
            }
            spectra.rows.push(SpectrumRow {
                section,
                channel: name.clone(),
                kind: SpectrumKind::Psd,
                band_hz: None,
                level_db: None,
                frequency_hz: Some(f),
                psd: Some(p * factor * factor),
            });
        }
        Ok(opts.segment_len)
    };
    let f_max = top.upper_hz();
    let mut level_rows = Vec::new();
    let mut segment_len = 0;
    let mut coverage = None;
    let mut lowest: Option<Band> = None;
    for (k, sec) in cx.sections.iter().enumerate() {
        let base = VIBRATION_VEHICLE_CHANNELS * n_cars + k * VIBRATION_SECTION_CHANNELS;
        let p = sec.name.prefix();
        let (r0, r1) = records[k];
        if sec.name != SectionName::Fastener {
            s.set_si(&format!("{p}x_m"), sec.dofs.x_m);
            for (j, layer) in LEVEL_LAYERS.iter().enumerate() {
                let w = channel(base + j);
                s.set_si(&format!("{p}{layer}_disp_max_mm"), max(&w[open..close]));
                let a = channel(base + 3 + j);
                s.set_si(&format!("{p}{layer}_acc_max_ms2"), abs_max(&a[open..close]));
                let lp = lowpass_zero_phase(&a, fs, spec.output.acc_lowpass_hz);
                s.set_si(&format!("{p}{layer}_acc_lp_max_ms2"), abs_max(&lp[open..close]));
            }
        }
        for (j, layer) in LEVEL_LAYERS.iter().enumerate() {
            let a = channel(base + 3 + j);
            let x = &a[r0..r1];
            let name = history_column_name(&CHANNELS[ch::rail_acc + j]);
            segment_len = psd_rows(sec.name.as_str(), name.clone(), x, 1.0, f_max)?;
            if !levels_resolved {
                continue;
            }
            let levels = third_octave_levels(x, dt, &level_options).map_err(input)?;
            lowest = Some(levels.lowest());
            s.set_si(
                &level_column(sec.name, layer, "acc_overall_db"),
                levels.overall_db,
            );
            if let Ok(vlz) = levels.weighted_overall(&ISO_2631_1985_Z) {
                s.set_si(&level_column(sec.name, layer, "acc_vlz_db"), vlz.level_db);
                s.set_si("vlz_lowest_band_hz", vlz.coverage.lowest.nominal_hz());
            }
            if let Ok(jgj) = levels.weighted_max(&JGJ_T_170_2009_Z) {
                s.set_si(&level_column(sec.name, layer, "acc_jgj_max_db"), jgj.level_db);
                s.set_si(
                    &level_column(sec.name, layer, "acc_jgj_band_hz"),
                    jgj.band.nominal_hz(),
                );
                coverage = Some(jgj.coverage);
            }
            for b in &levels.bands {
                level_rows.push(SpectrumRow {
                    section: sec.name.as_str(),
                    channel: name.clone(),
                    kind: SpectrumKind::ThirdOctave,
                    band_hz: Some([
                        b.band.nominal_hz(),
                        b.band.centre_hz(),
                        b.band.lower_hz(),
                        b.band.upper_hz(),
                    ]),
                    level_db: Some(b.level_db),
                    frequency_hz: None,
                    psd: None,
                });
            }
        }
    }
    s.set_si("level_reference_ms2", v.reference_m_s2);
    s.set_si("level_record_s", record_len as f64 * dt);
    s.set_text("level_record", record_kind);
    if let Some(b) = lowest {
        s.set_si("level_lowest_band_hz", b.nominal_hz());
    }
    s.set_si("level_highest_band_hz", top.nominal_hz());
    if let Some(c) = coverage {
        s.set_si("jgj_lowest_band_hz", c.lowest.nominal_hz());
        s.set_si("jgj_highest_band_hz", c.highest.nominal_hz());
    }

    // Ride comfort on the car-body floor of each car: z̈_c − x·β̈_c (x forward; pitch positive
    // front up, deflection positive downward, docs/model.md §2), over the whole evaluation
    // window. The run-wide columns are the worst car (docs/model.md §12).
    let fp = &v.floor_points;
    let lead_lc = cx.sys.vehicle().half_bogie_distance_m;
    s.set_si("floor_front_x_m", fp.front_m.unwrap_or(lead_lc));
    s.set_si("floor_rear_x_m", fp.rear_m.unwrap_or(-lead_lc));
    let window_n = close - open;
    let sperling_window = v.sperling_window_s.min(window_n as f64 * dt);
    s.set_si("sperling_window_s", sperling_window);
    let (mut aw_max, mut wz_max, mut cb_peak) = (0.0f64, f64::NEG_INFINITY, 0.0f64);
    let (mut aw_car, mut wz_car) = (0usize, 0usize);
    let mut point_aw = [f64::NEG_INFINITY; 3];
    let mut point_wz = [f64::NEG_INFINITY; 3];
    let mut car_cb_peak = vec![0.0f64; n_cars];
    for (k, car_cb) in car_cb_peak.iter_mut().enumerate() {
        let c0 = VIBRATION_VEHICLE_CHANNELS * k;
        let (zc, beta) = (channel(c0), channel(c0 + 1));
        let lc = cx.sys.train().car(k).half_bogie_distance_m;
        let points = [
            ("front", fp.front_m.unwrap_or(lc)),
            ("centre", fp.centre_m),
            ("rear", fp.rear_m.unwrap_or(-lc)),
        ];
        let (mut car_aw, mut car_wz) = (0.0f64, f64::NEG_INFINITY);
        for (i, (name, x)) in points.into_iter().enumerate() {
            let floor: Vec<f64> = zc.iter().zip(&beta).map(|(z, b)| z - x * b).collect();
            let w = &floor[open..close];
            let aw = weighted_rms(w, dt, &WK).map_err(input)?;
            let opts = SperlingOptions {
                window_s: sperling_window,
                ..SperlingOptions::default()
            };
            let wz = sperling_vertical(w, dt, &opts).map_err(input)?.value();
            point_aw[i] = point_aw[i].max(aw);
            point_wz[i] = point_wz[i].max(wz);
            car_aw = car_aw.max(aw);
            car_wz = car_wz.max(wz);
            let lp = lowpass_zero_phase(&floor, fs, CARBODY_CHECK_LOWPASS_HZ);
            let mean = lp[open..close].iter().sum::<f64>() / window_n as f64;
            let centred: Vec<f64> = lp[open..close].iter().map(|a| a - mean).collect();
            *car_cb = car_cb.max(percentile_peak(&centred).map_err(input)?);
            if name == "centre" && k == 0 {
                psd_rows("vehicle", "carbody_acc_ms2".into(), w, 1.0, f_max)?;
            }
        }
        s.set_si(&car_column(k + 1, "carbody_aw_max_ms2"), car_aw);
        s.set_si(&car_column(k + 1, "carbody_wz_max"), car_wz);
        if k == 0 || car_aw > aw_max {
            aw_car = k;
        }
        if k == 0 || car_wz > wz_max {
            wz_car = k;
        }
        aw_max = aw_max.max(car_aw);
        wz_max = wz_max.max(car_wz);
        cb_peak = cb_peak.max(*car_cb);
    }
    for (i, name) in ["front", "centre", "rear"].into_iter().enumerate() {
        s.set_si(&format!("carbody_{name}_aw_ms2"), point_aw[i]);
        s.set_si(&format!("carbody_{name}_wz"), point_wz[i]);
    }
    s.set_count("carbody_aw_max_car", aw_car as u64 + 1);
    s.set_count("carbody_wz_max_car", wz_car as u64 + 1);
    s.set_si("carbody_aw_max_ms2", aw_max);
    let grade = comfort_grade(aw_max).map_err(input)?;
    s.set_text(
        "carbody_aw_comfort",
        match grade.also {
            Some(also) => format!("{} (also {})", grade.grade.description(), also.description()),
            None => grade.grade.description().to_string(),
        },
    );
    s.set_si("carbody_wz_max", wz_max);
    s.set_text(
        "carbody_wz_grade",
        format!("{:?}", gb_t_5599_ride_grade(wz_max)).to_lowercase(),
    );
    s.set_si("carbody_acc_lp10_q9985_ms2", cb_peak);

    // Contact forces of every wheel over the evaluation window: per car and where the extremes
    // are (docs/model.md §12).
    train_contact_columns(cx, &channel, open, close, s);

    // Running safety: each wheel's force low-passed at 20 Hz over the whole run, percentiles
    // over the evaluation window; each car checked with its own P0 (the leading car's wheels
    // are the `w1`…`w4` columns), the run-wide values the worst wheel of the train.
    let set = limit_set(&v.limit_set).map_err(input)?;
    let (mut q_max, mut reduction) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut checks_per_car = Vec::with_capacity(n_cars);
    for (k, &car_cb) in car_cb_peak.iter().enumerate() {
        let p0 = cx.sys.train().p0_n(k);
        let (mut car_q, mut car_reduction) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for w in 0..4 {
            let f = channel(VIBRATION_VEHICLE_CHANNELS * k + 2 + w);
            let st = railsweep_model::vibration::wheel_force_stats(&f, dt, p0, open..close).map_err(input)?;
            car_q = car_q.max(st.q_high_n);
            car_reduction = car_reduction.max(st.reduction_rate);
            if k == 0 {
                s.set_si(&format!("contact_force_w{}_q9985_kn", w + 1), st.q_high_n);
                let name = history_column_name(&CHANNELS[ch::contact_force_w1 + w]);
                psd_rows("vehicle", name, &f[open..close], 1e-3, f_max)?;
            }
        }
        q_max = q_max.max(car_q);
        reduction = reduction.max(car_reduction);
        let car_wz = s.get(&car_column(k + 1, "carbody_wz_max")).unwrap_or(f64::NAN);
        let measures = RunningMeasures {
            static_wheel_load_n: Some(p0),
            wheel_load_reduction_rate: Some(car_reduction),
            max_vertical_wheel_force_n: Some(car_q),
            car_body_vertical_acceleration_m_s2: Some(car_cb),
            sperling_vertical: Some(car_wz).filter(|w| w.is_finite()),
        };
        checks_per_car.push(check(set, &measures).map_err(input)?);
    }
    s.set_si("contact_force_q9985_max_kn", q_max);
    s.set_si("wheel_load_reduction_q015_max", reduction);

    let all = || checks_per_car.iter().flatten();
    let verdict = if all().any(|c| c.verdict == Verdict::Fail) {
        "fail"
    } else if all().any(|c| c.verdict == Verdict::Pass) {
        "pass"
    } else {
        "not_evaluated"
    };
    let describe = |checks: &Vec<railsweep_model::vibration::CriterionCheck>| -> Vec<String> {
        checks
            .iter()
            .map(|c| {
                format!(
                    "{} = {} {} {}: {} ({})",
                    c.criterion.name(),
                    c.value.map_or("null".into(), |x| format!("{x:.6}")),
                    c.comparison,
                    c.limit.map_or("null".into(), |x| format!("{x}")),
                    format!("{:?}", c.verdict).to_lowercase(),
                    if c.provenance.confirmed {
                        "confirmed"
                    } else {
                        "unconfirmed"
                    }
                )
            })
            .collect()
    };
    let detail: Vec<String> = if n_cars == 1 {
        describe(&checks_per_car[0])
    } else {
        checks_per_car
            .iter()
            .enumerate()
            .flat_map(|(k, c)| {
                describe(c)
                    .into_iter()
                    .map(move |d| format!("car {}: {d}", k + 1))
            })
            .collect()
    };
    s.set_text("limit_set", set.name);
    s.set_text("limit_check", verdict);
    s.set_text("limit_check_detail", detail.join("; "));
    s.set_count(
        "limit_unconfirmed_count",
        set.limits.iter().filter(|l| !l.provenance.confirmed).count() as u64,
    );

    level_rows.append(&mut spectra.rows);
    spectra.rows = level_rows;
    let sections: Vec<String> = cx
        .sections
        .iter()
        .map(|s| format!("{} at x = {} m", s.name.as_str(), s.dofs.x_m))
        .collect();
    spectra.metadata = vec![
        ("level_reference_m_s2".into(), format!("{}", v.reference_m_s2)),
        (
            "level_record".into(),
            format!(
                "{} ({} s, {} samples at dt = {dt} s)",
                if record_kind == "passage" {
                    "passage: centred on the car-body centre passing each section"
                } else {
                    "window: the whole evaluation window"
                },
                record_len as f64 * dt,
                record_len
            ),
        ),
        (
            "third_octave".into(),
            "IEC 61260-1 base-10 bands, ISO 266 nominal labels; Hann-windowed FFT, bin energies summed into bands \
             (docs/vibration.md §3, §4)"
                .into(),
        ),
        (
            "psd".into(),
            format!(
                "Welch, periodic Hann window, segments of the largest power of two <= n/4 samples ({segment_len} for the \
                 section records), 50 % overlap, mean removed per segment; one-sided, channel unit² per Hz \
                 (docs/vibration.md §6)"
            ),
        ),
        (
            "weights_status".into(),
            "VLz: ISO 2631-1:1985 Z weights (unconfirmed); JGJ/T 170-2009 Z weights (unconfirmed); docs/vibration.md §12"
                .into(),
        ),
        ("sections".into(), sections.join(", ")),
    ];
    Ok(spectra)
}

/// The per-car contact-force columns, the car and wheel of the extremes and, for a train, the
/// run-wide peaks over every wheel and car (docs/model.md §12). For a single vehicle the
/// run-wide columns are the runner's (the same samples: the tests hold them equal).
fn train_contact_columns(
    cx: &Context,
    channel: &dyn Fn(usize) -> Vec<f64>,
    open: usize,
    close: usize,
    s: &mut Summary,
) {
    let train = cx.sys.train();
    let n_cars = train.n_cars();
    s.set_count("n_cars", n_cars as u64);
    let (mut p_max, mut p_min) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut at_max, mut at_min) = ((0, 0), (0, 0));
    let mut reduction = f64::NEG_INFINITY;
    for k in 0..n_cars {
        let (mut car_max, mut car_min) = (f64::NEG_INFINITY, f64::INFINITY);
        for w in 0..4 {
            let f = channel(VIBRATION_VEHICLE_CHANNELS * k + 2 + w);
            for &p in &f[open..close] {
                if p > car_max {
                    car_max = p;
                }
                if p < car_min {
                    car_min = p;
                }
                if p > p_max {
                    p_max = p;
                    at_max = (k, w);
                }
                if p < p_min {
                    p_min = p;
                    at_min = (k, w);
                }
            }
        }
        let p0 = train.p0_n(k);
        reduction = reduction.max((p0 - car_min) / p0);
        s.set_si(&car_column(k + 1, "contact_force_max_kn"), car_max);
        s.set_si(&car_column(k + 1, "contact_force_min_kn"), car_min);
    }
    s.set_count("contact_force_max_car", at_max.0 as u64 + 1);
    s.set_count("contact_force_max_wheel", at_max.1 as u64 + 1);
    s.set_count("contact_force_min_car", at_min.0 as u64 + 1);
    s.set_count("contact_force_min_wheel", at_min.1 as u64 + 1);
    if n_cars == 1 {
        return;
    }
    s.set_si("contact_force_max_kn", p_max);
    s.set_si("contact_force_min_kn", p_min);
    s.set_si("wheel_load_reduction_max", reduction);
    // Vehicle accelerations over every car: car body from the comfort channels, bogies and
    // wheelsets from the train channels after the sections.
    let fs = 1.0 / cx.spec.dt_s;
    let fc = cx.spec.output.acc_lowpass_hz;
    let base = VIBRATION_VEHICLE_CHANNELS * n_cars + VIBRATION_SECTION_CHANNELS * cx.sections.len();
    let peak = |x: &[f64]| abs_max(&x[open..close]);
    let (mut cb, mut bogie, mut ws, mut cb_lp, mut bogie_lp, mut ws_lp) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..n_cars {
        let zc = channel(VIBRATION_VEHICLE_CHANNELS * k);
        cb = cb.max(peak(&zc));
        cb_lp = cb_lp.max(peak(&lowpass_zero_phase(&zc, fs, fc)));
        let t = base + TRAIN_CAR_CHANNELS * k;
        for b in 0..2 {
            let a = channel(t + b);
            bogie = bogie.max(peak(&a));
            if b == 0 {
                bogie_lp = bogie_lp.max(peak(&lowpass_zero_phase(&a, fs, fc)));
            }
        }
        for w in 0..4 {
            let a = channel(t + 2 + w);
            ws = ws.max(peak(&a));
            if w == 0 {
                ws_lp = ws_lp.max(peak(&lowpass_zero_phase(&a, fs, fc)));
            }
        }
    }
    s.set_si("carbody_acc_max_ms2", cb);
    s.set_si("bogie_acc_max_ms2", bogie);
    s.set_si("wheelset_acc_max_ms2", ws);
    s.set_si("carbody_acc_lp_max_ms2", cb_lp);
    s.set_si("bogie_front_acc_lp_max_ms2", bogie_lp);
    s.set_si("wheelset1_acc_lp_max_ms2", ws_lp);
}
