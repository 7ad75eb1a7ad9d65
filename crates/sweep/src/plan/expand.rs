//! Expansion of a sweep file into its jobs: a validated [`Plan`] that decodes any job id into
//! its job, without holding the whole grid in memory.
//!
//! Job `id` (0-based) is row-major over the dimensions in file order — the axes (first
//! outermost), then the zip groups, then the realisation (innermost):
//! `id = ((i_0 · n_1 + i_1) · n_2 + …) · R + r`; a `design` is the last of these dimensions
//! (its row index the last `i`), so every design row meets the same R realisations. Each job is the base's canonical job with
//! the base's `set`, the sweep's `output.history_stride`, then its axis values applied as
//! dotted-path overrides (axes in file order, then zip groups, then the design row), its derived `seed` set
//! ([`crate::plan::seed`]), deserialised by [`job::typed`] and checked by [`validate`].
//!
//! Every axis value is checked alone first (errors name `axes.PATH[i]`), then every job of
//! the grid (errors name `job N` and its overrides), before anything runs.
//!
//! The sweep hash ([`Plan::hash`]) is SHA-256 over a versioned text of the parameter columns,
//! the history settings and every job's id, realisation, seed, parameter cells and canonical
//! JSON: it changes exactly when what would be simulated or written changes. A `profile_file`
//! path enters as written (relative to the sweep file's folder), so moving the folder does
//! not change it.

use std::collections::HashMap;
use std::path::Path;

use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::job::cell::{Cell, ColType};
use crate::job::paths::{get_path, set_path};
use crate::job::resolve as job;
use crate::job::spec::{Irregularity, JobSpec};
use crate::job::validate::validate;
use crate::plan::seed::{derive_seed, irregularity_label};
use crate::plan::sweep_file::{one_line, short, AxisDef, SweepError, SweepFile, DEFAULT_JOB_LIMIT};

/// Most jobs any sweep may hold, whatever `--yes` or `max_jobs` say.
pub const HARD_JOB_LIMIT: u64 = 1_000_000_000;

/// The version tag of the sweep hash.
pub const HASH_VERSION: &str = "railsweep-sweep-hash-v1";

/// One swept path with its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The dotted parameter path, which is also its column name in `summary.parquet`.
    pub path: String,
    /// Where it is in the file: `axes.speed_kmh`, `zip[0].track.rail_pad.stiffness_n_per_m`.
    pub field: String,
    /// The values as written in the file (ranges expanded).
    pub written: Vec<Value>,
    /// The values applied to the canonical job (preset names expanded).
    pub applied: Vec<Value>,
    /// The values of its `summary.parquet` column.
    pub cells: Vec<Cell>,
    /// The type of its `summary.parquet` column.
    pub col_type: ColType,
}

/// One dimension of the grid: an axis, or a zip group whose axes advance together.
#[derive(Debug, Clone, PartialEq)]
pub enum Dim {
    /// One axis of `axes`.
    Axis(Axis),
    /// A group of `zip`.
    Zip {
        /// Its index in the file's `zip` list.
        index: usize,
        /// Its axes, all of one length.
        axes: Vec<Axis>,
    },
    /// The sampled design: one row per run, one axis per parameter path (`design.parameters.PATH`).
    Design {
        /// One axis per parameter path, one value per design row.
        axes: Vec<Axis>,
    },
}

impl Dim {
    /// The axes of the dimension (one for an axis).
    pub fn axes(&self) -> &[Axis] {
        match self {
            Dim::Axis(a) => std::slice::from_ref(a),
            Dim::Zip { axes, .. } | Dim::Design { axes } => axes,
        }
    }

    /// The number of values along the dimension.
    pub fn len(&self) -> usize {
        self.axes()[0].cells.len()
    }

    /// Whether the dimension has no values (a plan refuses such a dimension).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A validated sweep: the base job, the dimensions and the job count.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The sweep file it came from.
    pub sweep: SweepFile,
    /// The canonical base job (presets expanded, defaults filled, `set` and stride applied).
    pub base: Value,
    /// The irregularity label of the base job.
    pub base_label: String,
    /// The grid's dimensions, outermost first (axes, zip groups, the design); realisations
    /// innermost.
    pub dims: Vec<Dim>,
    /// The number of jobs: the product of the dimensions' lengths and the realisations.
    pub n_jobs: u64,
}

/// One job of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedJob {
    /// The job id, 0-based in row-major order (module docs).
    pub id: u64,
    /// The realisation index, `0..realisations`.
    pub realisation: u32,
    /// The job's irregularity seed, derived from the sweep seed ([`crate::plan::seed`]).
    pub seed: u64,
    /// `(path, value as written)` for every axis, in column order.
    pub overrides: Vec<(String, Value)>,
    /// `(column, value)` for every swept path, in column order.
    pub params: Vec<(String, Cell)>,
    /// The typed job, seed set; a `profile_file` path as written (see [`Plan::runnable`]).
    pub spec: JobSpec,
}

/// The names of the history channels the runner writes besides `t_s` and `x_front_m`.
pub fn history_channel_names() -> Vec<String> {
    crate::job::schema::history_channel_names()
}

/// The typed and validated job of a canonical value, or a one-line reason.
fn typed_valid(canonical: &Value, source: &str) -> Result<JobSpec, String> {
    let spec = job::typed(canonical, source).map_err(|e| one_line(&e.message))?;
    validate(&spec).map_err(|e| one_line(&e.message))?;
    Ok(spec)
}

/// The preset kind (`"vehicle"` or `"track"`) a preset name at `path` stands for: `vehicle`,
/// `track`, and a segment's structure `track.segments[k].track` (docs/model.md §3, "Segments").
fn preset_kind(path: &str) -> Option<&'static str> {
    match path {
        "vehicle" => Some("vehicle"),
        "track" => Some("track"),
        p if p.starts_with("track.segments[") && p.ends_with("].track") => Some("track"),
        _ => None,
    }
}

/// The column value of a path in a typed job (a preset name as written).
fn cell_of(path: &str, written: &Value, spec: &JobSpec) -> Cell {
    if path == "irregularity" {
        return Cell::Utf8(irregularity_label(&spec.irregularity));
    }
    if let (Value::String(s), Some(_)) = (written, preset_kind(path)) {
        return Cell::Utf8(s.clone());
    }
    let resolved = serde_json::to_value(spec).expect("a job serialises");
    match get_path(&resolved, path) {
        Some(Value::Number(n)) => {
            if let Some(u) = n.as_u64() {
                Cell::U64(u)
            } else if let Some(i) = n.as_i64() {
                Cell::I64(i)
            } else {
                Cell::F64(n.as_f64().unwrap_or(f64::NAN))
            }
        }
        Some(Value::String(s)) => Cell::Utf8(s.clone()),
        Some(Value::Bool(b)) => Cell::Bool(*b),
        Some(Value::Null) | None => Cell::Null,
        Some(other) => Cell::Utf8(other.to_string()),
    }
}

/// One column type for all the cells of an axis, and the cells converted to it.
fn unify(cells: Vec<Cell>) -> (ColType, Vec<Cell>) {
    let types: Vec<ColType> = cells.iter().filter_map(Cell::col_type).collect();
    let numeric = |t: &ColType| matches!(t, ColType::F64 | ColType::U64 | ColType::I64);
    let mut candidates = Vec::new();
    if let Some(first) = types.first() {
        if types.iter().all(|t| t == first) {
            candidates.push(*first);
        }
        if types.iter().all(numeric) {
            if !types.contains(&ColType::F64) {
                candidates.push(ColType::I64);
            }
            candidates.push(ColType::F64);
        }
    }
    candidates.push(ColType::Utf8);
    for t in candidates {
        if let Some(converted) = cells.iter().map(|c| c.convert(t)).collect::<Option<Vec<_>>>() {
            return (t, converted);
        }
    }
    unreachable!("every cell converts to text")
}

/// The axes of a design: one per parameter path, the sampled values as f64 cells. Each path
/// must name a real-valued field of the base job; the first row is validated here (every row
/// by [`Plan::hash`]).
fn design_axes(
    def: &crate::plan::design::DesignDef,
    base: &Value,
    src: &str,
) -> Result<Vec<Axis>, SweepError> {
    let values = &def.design.values;
    let mut axes = Vec::with_capacity(def.paths.len());
    for (j, path) in def.paths.iter().enumerate() {
        let field = format!("design.parameters.{path}");
        match get_path(base, path) {
            Some(Value::Number(n)) if n.is_f64() => {}
            other => {
                return Err(SweepError::new(
                    src,
                    &field,
                    other,
                    "allowed only real-valued (f64) fields of the job; `railsweep presets` lists them",
                ))
            }
        }
        let mut written = Vec::with_capacity(values.rows());
        let mut cells = Vec::with_capacity(values.rows());
        for row in values.iter_rows() {
            let v = row[j];
            let n = serde_json::Number::from_f64(v).ok_or_else(|| {
                SweepError::new(
                    src,
                    &field,
                    None,
                    format!("sampled a non-finite value {v}; allowed finite values"),
                )
            })?;
            written.push(Value::Number(n));
            cells.push(Cell::F64(v));
        }
        axes.push(Axis {
            path: path.clone(),
            field,
            applied: written.clone(),
            written,
            cells,
            col_type: ColType::F64,
        });
    }
    let mut job = base.clone();
    for a in &axes {
        set_path(&mut job, &a.path, a.applied[0].clone())
            .map_err(|e| SweepError::new(src, &a.field, None, e.to_string()))?;
    }
    typed_valid(&job, src).map_err(|m| SweepError::new(src, "design (row 0)", None, m))?;
    Ok(axes)
}

impl Plan {
    /// Expands and validates a sweep file (each axis value alone; [`Plan::hash`] checks the
    /// whole grid).
    pub fn new(sweep: SweepFile) -> Result<Plan, SweepError> {
        let src = sweep.source.clone();
        let err = |field: &str, value: Option<&Value>, msg: String| SweepError::new(&src, field, value, msg);

        // The base job.
        if sweep.base.get("seed").is_some() {
            return Err(err(
                "base.seed",
                sweep.base.get("seed"),
                "not allowed in a sweep: every job's seed derives from the sweep's `seed` and `realisations`"
                    .into(),
            ));
        }
        let mut base = job::canonical_job(&sweep.base, Path::new(""), &src)
            .map_err(|e| err("base", None, one_line(&e.message)))?;
        let set =
            job::set_overrides(&sweep.base, &src).map_err(|e| err("base.set", None, one_line(&e.message)))?;
        job::apply_overrides(&mut base, &set, &src)
            .map_err(|e| err("base.set", None, one_line(&e.message)))?;
        if let Some(stride) = sweep.output.history_stride {
            let in_base = get_path(&sweep.base, "output.history_stride").is_some()
                || set.iter().any(|(p, _)| p == "output.history_stride");
            if in_base {
                return Err(err(
                    "output.history_stride",
                    Some(&Value::from(stride)),
                    "given twice: also in base; keep one".into(),
                ));
            }
            set_path(&mut base, "output.history_stride", Value::from(stride))
                .map_err(|e| err("output.history_stride", None, e.to_string()))?;
        }
        let base_spec = typed_valid(&base, &src).map_err(|m| err("base", None, m))?;
        let base_label = irregularity_label(&base_spec.irregularity);

        // Axis and design paths: known, distinct, not nested in one another.
        let design_defs: Vec<AxisDef> = sweep
            .design
            .iter()
            .flat_map(|d| d.paths.iter())
            .map(|p| AxisDef {
                path: p.clone(),
                field: format!("design.parameters.{p}"),
                values: Vec::new(),
            })
            .collect();
        let defs: Vec<(Option<usize>, &AxisDef)> = sweep
            .axes
            .iter()
            .map(|a| (None, a))
            .chain(
                sweep
                    .zip
                    .iter()
                    .enumerate()
                    .flat_map(|(g, group)| group.iter().map(move |a| (Some(g), a))),
            )
            .chain(design_defs.iter().map(|a| (None, a)))
            .collect();
        for (i, (_, a)) in defs.iter().enumerate() {
            match a.path.as_str() {
                "seed" => {
                    return Err(err(
                        &a.field,
                        None,
                        "the seed is not an axis: each job's seed derives from the sweep's `seed`; use `realisations`".into(),
                    ))
                }
                "realisation" | "realisations" => {
                    return Err(err(&a.field, None, "`realisations` is a top-level count, not an axis".into()))
                }
                _ => {}
            }
            if get_path(&base, &a.path).is_none() || a.path.is_empty() {
                let e = set_path(&mut base.clone(), &a.path, Value::Null)
                    .err()
                    .map(|e| e.to_string());
                return Err(err(
                    &a.field,
                    None,
                    e.unwrap_or_else(|| format!("`{}` is not a parameter path", a.path)),
                ));
            }
            for (_, b) in &defs[..i] {
                if a.path == b.path {
                    return Err(err(
                        &a.field,
                        None,
                        format!(
                            "duplicate axis: `{}` is also swept by {}; allowed each path in one of axes, zip and design",
                            a.path, b.field
                        ),
                    ));
                }
                let nested = |x: &str, y: &str| {
                    x.starts_with(y) && matches!(x.as_bytes().get(y.len()), Some(b'.' | b'['))
                };
                if nested(&a.path, &b.path) || nested(&b.path, &a.path) {
                    return Err(err(
                        &a.field,
                        None,
                        format!(
                            "overlaps {}: a path and a path inside it cannot both be swept",
                            b.field
                        ),
                    ));
                }
            }
        }

        // Each axis value (each zip row) alone on the base.
        // A spectrum or a pad scatter (docs/model.md §3) makes realisations differ.
        let seeded = |spec: &JobSpec| {
            matches!(spec.irregularity, Irregularity::Spectrum(_))
                || railsweep_model::track::defects::uses_seed(spec.track.defects())
        };
        let mut any_spectrum = seeded(&base_spec);
        let mut probe = |group: &[&AxisDef], row: usize| -> Result<(Vec<Value>, Vec<Cell>), SweepError> {
            let mut job = base.clone();
            let mut applied = Vec::new();
            for a in group {
                let written = &a.values[row];
                let field = format!("{}[{row}]", a.field);
                let value = match (preset_kind(&a.path), written) {
                    (Some(key), Value::String(name)) => {
                        job::preset_value(key, name).map_err(|e| err(&field, Some(written), e.to_string()))?
                    }
                    // A train object: its cars may be preset names (docs/model.md §12).
                    (Some("vehicle"), Value::Object(_)) => job::expand_vehicle(written, &src)
                        .map_err(|e| err(&field, Some(written), e.message.clone()))?,
                    _ => written.clone(),
                };
                set_path(&mut job, &a.path, value.clone())
                    .map_err(|e| err(&field, Some(written), e.to_string()))?;
                applied.push(value);
            }
            let spec = typed_valid(&job, &src).map_err(|m| {
                let field = group
                    .iter()
                    .map(|a| format!("{}[{row}]", a.field))
                    .collect::<Vec<_>>()
                    .join(", ");
                let shown = if group.len() == 1 {
                    Some(&group[0].values[row])
                } else {
                    None
                };
                err(&field, shown, m)
            })?;
            any_spectrum |= seeded(&spec);
            let cells = group
                .iter()
                .map(|a| cell_of(&a.path, &a.values[row], &spec))
                .collect();
            Ok((applied, cells))
        };
        let mut build = |group: &[&AxisDef]| -> Result<Vec<Axis>, SweepError> {
            let n = group[0].values.len();
            let mut applied = vec![Vec::with_capacity(n); group.len()];
            let mut cells = vec![Vec::with_capacity(n); group.len()];
            for row in 0..n {
                let (a, c) = probe(group, row)?;
                for (k, (a, c)) in a.into_iter().zip(c).enumerate() {
                    applied[k].push(a);
                    cells[k].push(c);
                }
            }
            let axes: Vec<Axis> = group
                .iter()
                .zip(applied.into_iter().zip(cells))
                .map(|(def, (applied, cells))| {
                    let (col_type, cells) = unify(cells);
                    Axis {
                        path: def.path.clone(),
                        field: def.field.clone(),
                        written: def.values.clone(),
                        applied,
                        cells,
                        col_type,
                    }
                })
                .collect();
            // Distinct values (rows of a zip group).
            let mut seen: HashMap<String, usize> = HashMap::new();
            for row in 0..n {
                let key = axes
                    .iter()
                    .map(|a| format!("{:?}", a.cells[row]))
                    .collect::<Vec<_>>()
                    .join("\u{1f}");
                if let Some(first) = seen.insert(key, row) {
                    let field = if axes.len() == 1 {
                        format!("{}[{row}]", axes[0].field)
                    } else {
                        format!(
                            "zip row {row} of {}",
                            group[0].field.split('.').next().unwrap_or("zip")
                        )
                    };
                    let shown = if axes.len() == 1 {
                        Some(&axes[0].written[row])
                    } else {
                        None
                    };
                    return Err(err(
                        &field,
                        shown,
                        format!("duplicate of [{first}]; allowed distinct values"),
                    ));
                }
            }
            Ok(axes)
        };
        let mut dims = Vec::new();
        for a in &sweep.axes {
            dims.push(Dim::Axis(build(&[a])?.remove(0)));
        }
        for (index, group) in sweep.zip.iter().enumerate() {
            let refs: Vec<&AxisDef> = group.iter().collect();
            dims.push(Dim::Zip {
                index,
                axes: build(&refs)?,
            });
        }
        if let Some(def) = &sweep.design {
            dims.push(Dim::Design {
                axes: design_axes(def, &base, &src)?,
            });
        }

        if sweep.realisations > 1 && !any_spectrum {
            return Err(err(
                "realisations",
                Some(&Value::from(sweep.realisations)),
                "allowed 1 when no job has a spectrum irregularity or a pad scatter (every realisation would be the same job)"
                    .into(),
            ));
        }
        if let Some(names) = &sweep.output.channels {
            let known = history_channel_names();
            if let Some(bad) = names.iter().find(|n| !crate::job::schema::is_history_channel(n)) {
                let why = if bad == "t_s" || bad == "x_front_m" {
                    "always written; list only the other channels".to_string()
                } else {
                    format!(
                        "not a history channel; allowed: {}, and with output.history_every_wheel car2_contact_force_w1_kn … car{}_contact_force_w4_kn",
                        known.join(", "),
                        crate::job::schema::MAX_CARS
                    )
                };
                return Err(err(
                    "output.history_channels",
                    Some(&Value::String(bad.clone())),
                    why,
                ));
            }
        }

        let mut n_jobs = u64::from(sweep.realisations);
        for d in &dims {
            n_jobs = n_jobs.saturating_mul(d.len() as u64);
        }
        if n_jobs > HARD_JOB_LIMIT {
            return Err(err(
                "axes",
                None,
                format!("the sweep expands to {n_jobs} jobs; allowed at most {HARD_JOB_LIMIT}"),
            ));
        }
        if let Some(max) = sweep.max_jobs {
            if n_jobs > max {
                return Err(err(
                    "max_jobs",
                    Some(&Value::from(max)),
                    format!("the sweep expands to {n_jobs} jobs, more than max_jobs; shrink the axes or raise max_jobs"),
                ));
            }
        }
        Ok(Plan {
            sweep,
            base,
            base_label,
            dims,
            n_jobs,
        })
    }

    /// Refuses a sweep above [`DEFAULT_JOB_LIMIT`] jobs unless `yes` or the file's `max_jobs`
    /// allows it.
    pub fn check_limit(&self, yes: bool) -> Result<(), SweepError> {
        if self.n_jobs > DEFAULT_JOB_LIMIT && !yes && self.sweep.max_jobs.is_none() {
            return Err(SweepError::new(
                &self.sweep.source,
                "axes",
                None,
                format!(
                    "the sweep expands to {} jobs, more than {DEFAULT_JOB_LIMIT}; pass --yes to run them, or set max_jobs in the file",
                    self.n_jobs
                ),
            ));
        }
        Ok(())
    }

    /// The swept columns of `summary.parquet`: `(dotted path, type)`, in column order.
    pub fn param_columns(&self) -> Vec<(String, ColType)> {
        self.dims
            .iter()
            .flat_map(|d| d.axes())
            .map(|a| (a.path.clone(), a.col_type))
            .collect()
    }

    /// The axis index of every dimension and the realisation of job `id`.
    pub fn indices(&self, id: u64) -> (Vec<usize>, u32) {
        let r = u64::from(self.sweep.realisations);
        let realisation = (id % r) as u32;
        let mut rest = id / r;
        let mut idx = vec![0; self.dims.len()];
        for (d, dim) in self.dims.iter().enumerate().rev() {
            let n = dim.len() as u64;
            idx[d] = (rest % n) as usize;
            rest /= n;
        }
        (idx, realisation)
    }

    /// Job `id` (`id < n_jobs`), validated.
    pub fn job(&self, id: u64) -> Result<PlannedJob, SweepError> {
        let (idx, realisation) = self.indices(id);
        let mut canonical = self.base.clone();
        let mut overrides = Vec::new();
        let mut params = Vec::new();
        let field = format!("job {id}");
        for (dim, &i) in self.dims.iter().zip(&idx) {
            for a in dim.axes() {
                set_path(&mut canonical, &a.path, a.applied[i].clone())
                    .map_err(|e| SweepError::new(&self.sweep.source, &field, None, e.to_string()))?;
                overrides.push((a.path.clone(), a.written[i].clone()));
                params.push((a.path.clone(), a.cells[i].clone()));
            }
        }
        let mut spec = typed_valid(&canonical, &self.sweep.source).map_err(|m| {
            let shown: Vec<String> = overrides
                .iter()
                .map(|(p, v)| format!("{p} = {}", short(v)))
                .collect();
            SweepError::new(
                &self.sweep.source,
                format!("{field} ({})", shown.join(", ")),
                None,
                m,
            )
        })?;
        let seed = derive_seed(
            self.sweep.seed,
            &irregularity_label(&spec.irregularity),
            realisation,
        );
        spec.seed = seed;
        Ok(PlannedJob {
            id,
            realisation,
            seed,
            overrides,
            params,
            spec,
        })
    }

    /// The job as the runner takes it: a relative `profile_file` resolved against the sweep
    /// file's folder.
    pub fn runnable(&self, spec: &JobSpec) -> JobSpec {
        let mut spec = spec.clone();
        job::resolve_profile_path(&mut spec.irregularity, &self.sweep.dir);
        spec
    }

    /// Validates every job and returns the sweep hash (hex SHA-256; see the module docs).
    pub fn hash(&self) -> Result<String, SweepError> {
        let mut h = Sha256::new();
        let columns: Vec<Value> = self
            .param_columns()
            .into_iter()
            .map(|(n, t)| serde_json::json!([n, t.name()]))
            .collect();
        let out = &self.sweep.output;
        let precision = match out.precision {
            crate::output::history::Precision::F32 => "f32",
            crate::output::history::Precision::F64 => "f64",
        };
        let header = serde_json::json!({
            "columns": columns,
            "histories": out.histories,
            "history_channels": out.channels,
            "history_precision": precision,
            "realisations": self.sweep.realisations,
            "n_jobs": self.n_jobs,
        });
        h.update(format!("{HASH_VERSION}\n{header}\n").as_bytes());
        for id in 0..self.n_jobs {
            let job = self.job(id)?;
            let cells: Vec<String> = job
                .params
                .iter()
                .map(|(_, c)| match c {
                    Cell::F64(v) => format!("f64:{:016x}", v.to_bits()),
                    other => format!(
                        "{}:{}",
                        other.col_type().map_or("null", ColType::name),
                        other.text()
                    ),
                })
                .collect();
            let canonical = serde_json::to_string(&job.spec).expect("a job serialises");
            h.update(
                format!(
                    "{id}\t{}\t{}\t{}\t{canonical}\n",
                    job.realisation,
                    job.seed,
                    cells.join("\u{1f}")
                )
                .as_bytes(),
            );
        }
        Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
    }
}
