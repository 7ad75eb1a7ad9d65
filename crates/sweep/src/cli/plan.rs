//! `railsweep plan SWEEP`: validates a sweep file and prints its job count, its axes with their
//! values, its history settings and its first jobs (id, realisation, seed, overrides), without
//! simulating anything. Exit 0 when the file is valid, 2 otherwise.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::error::{CmdError, Done};
use crate::output::history::Precision;
use crate::output::jobs_table::{write_jobs_table, JobsTableError};
use crate::plan::expand::{Dim, Plan};
use crate::plan::shard::Shard;
use crate::plan::sweep_file::{SweepFile, DEFAULT_JOB_LIMIT};

/// Arguments of `railsweep plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// The sweep file (JSON).
    pub sweep: PathBuf,
    /// How many jobs to list.
    #[arg(long, default_value_t = 10)]
    pub first: u64,
    /// List the jobs of one shard (K/N or slurm, as `run` takes it).
    #[arg(long, value_name = "K/N|slurm")]
    pub shard: Option<String>,
    /// Validate every job and compute the sweep hash even above 10 000 jobs.
    #[arg(long)]
    pub yes: bool,
    /// Print only the job count (after validating every job), for scripts.
    #[arg(long)]
    pub count: bool,
    /// Also write the job table (job_id, realisation, seed, one column per swept or sampled
    /// path) as Parquet, so that the design can drive another code.
    #[arg(long, value_name = "FILE.parquet")]
    pub jobs_out: Option<PathBuf>,
}

/// `railsweep plan`: the job count alone with `--count`, the plan text otherwise.
pub fn run(args: &PlanArgs) -> Result<Done, CmdError> {
    if let Some(path) = &args.jobs_out {
        let plan = Plan::new(SweepFile::read(&args.sweep)?)?;
        plan.check_limit(args.yes)?;
        write_jobs_table(&plan, path).map_err(|e| match e {
            JobsTableError::Plan(e) => CmdError::from(e),
            JobsTableError::Io(m) => CmdError::Io(m),
        })?;
        eprintln!(
            "{}: {} jobs written to {}",
            plan.sweep.source,
            plan.n_jobs,
            path.display()
        );
    }
    if args.count {
        println!("{}", job_count(args)?);
    } else {
        print!("{}", plan_text(args)?);
    }
    Ok(Done::Ok)
}

fn values_text(cells: &[crate::job::cell::Cell]) -> String {
    let texts: Vec<String> = cells.iter().map(|c| c.text()).collect();
    if texts.len() <= 10 {
        texts.join(", ")
    } else {
        format!(
            "{}, …, {}",
            texts[..8].join(", "),
            texts[texts.len() - 2..].join(", ")
        )
    }
}

/// The job count of a sweep file, after validating every job (above the job limit only with
/// `--yes`, as `run` requires).
pub fn job_count(args: &PlanArgs) -> Result<u64, CmdError> {
    let plan = Plan::new(SweepFile::read(&args.sweep)?)?;
    plan.check_limit(args.yes)?;
    plan.hash()?;
    Ok(plan.n_jobs)
}

/// What job `id` solves: its DOF count and steps, and whether the mesh is the whole track or a
/// moving window over it (docs/model.md §7), from the model built as a run builds it (nothing is
/// stepped).
fn mesh_line(plan: &Plan, id: u64) -> Result<String, CmdError> {
    let job = plan.job(id)?;
    let spec = plan.runnable(&job.spec);
    Ok(match crate::job::prepare::prepare(&spec) {
        Ok(p) => {
            use railsweep_integrator::System as _;
            let (solved, length) = (p.system.track().length_m(), p.system.geometry().length_m());
            let mesh = if p.system.window().is_some() {
                format!("a moving window of {solved:.2} m over the {length:.2} m track")
            } else if p.system.geometry().is_segmented() {
                // Segments on the whole track: "full", a track the window would not be shorter
                // than, or Zhai's method (docs/model.md §7).
                let n = p.system.geometry().segments().len();
                format!("the whole {length:.2} m track: {n} segments")
            } else {
                format!("the whole {length:.2} m track")
            };
            format!(
                "job {id} solves {} DOFs ({mesh}) in {} steps",
                p.system.n_dof(),
                p.n_steps
            )
        }
        Err(e) => format!("job {id}: the model was not built: {e}"),
    })
}

/// The text `railsweep plan` prints.
pub fn plan_text(args: &PlanArgs) -> Result<String, CmdError> {
    let shard = args
        .shard
        .as_deref()
        .map(|s| Shard::parse(s, |k| std::env::var(k).ok()))
        .transpose()
        .map_err(CmdError::Input)?;
    let plan = Plan::new(SweepFile::read(&args.sweep)?)?;
    let mut s = String::new();
    let mut factors: Vec<String> = plan
        .dims
        .iter()
        .map(|d| match d {
            Dim::Axis(a) => format!("{} ({})", d.len(), a.path),
            Dim::Zip { index, .. } => format!("{} (zip[{index}])", d.len()),
            Dim::Design { .. } => format!("{} (design rows)", d.len()),
        })
        .collect();
    factors.push(format!("{} realisation(s)", plan.sweep.realisations));
    let _ = writeln!(
        s,
        "{}: {} jobs = {}",
        plan.sweep.source,
        plan.n_jobs,
        factors.join(" × ")
    );
    if plan.check_limit(args.yes).is_ok() {
        let hash = plan.hash()?;
        let _ = writeln!(s, "every job validated; sweep hash {hash}");
    } else {
        let _ = writeln!(
            s,
            "more than {DEFAULT_JOB_LIMIT} jobs: `railsweep run` needs --yes or max_jobs in the file; pass --yes here to validate every job"
        );
    }
    let _ = writeln!(
        s,
        "axes (job ids are row-major: the first axis outermost, the realisation innermost):"
    );
    for d in &plan.dims {
        match d {
            Dim::Axis(a) => {
                let _ = writeln!(
                    s,
                    "  {} ({}, {} values): {}",
                    a.path,
                    a.col_type.name(),
                    a.cells.len(),
                    values_text(&a.cells)
                );
            }
            Dim::Zip { index, axes } => {
                let _ = writeln!(s, "  zip[{index}] ({} rows, advancing together):", d.len());
                for a in axes {
                    let _ = writeln!(
                        s,
                        "    {} ({}): {}",
                        a.path,
                        a.col_type.name(),
                        values_text(&a.cells)
                    );
                }
            }
            Dim::Design { axes } => {
                let def = plan
                    .sweep
                    .design
                    .as_ref()
                    .expect("a design dimension has its definition");
                let _ = writeln!(s, "  design: {}", def.describe());
                for (a, p) in axes.iter().zip(&def.design.parameters) {
                    let _ = writeln!(s, "    {} ~ {}", a.path, p.distribution.to_json_value());
                }
                let _ = writeln!(s, "    first rows (sampled values, one column per parameter):");
                for row in def.design.values.iter_rows().take(5) {
                    let texts: Vec<String> = row.iter().map(|v| format!("{v:.6e}")).collect();
                    let _ = writeln!(s, "      {}", texts.join("  "));
                }
            }
        }
    }
    let _ = writeln!(
        s,
        "  realisation ({}): seed per job from sweep seed {} and the irregularity (base: {}), shared across the other axes",
        plan.sweep.realisations, plan.sweep.seed, plan.base_label
    );
    let out = &plan.sweep.output;
    let stride = plan
        .base
        .pointer("/output/history_stride")
        .map_or("?".to_string(), |v| v.to_string());
    if out.histories {
        let channels = out
            .channels
            .as_ref()
            .map_or("all channels".to_string(), |c| c.join(", "));
        let precision = if out.precision == Precision::F32 {
            "f32"
        } else {
            "f64"
        };
        let _ = writeln!(s, "histories: every {stride}th step, {channels}, {precision}");
    } else {
        let _ = writeln!(s, "histories: off");
    }
    let ids: Box<dyn Iterator<Item = u64>> = match shard {
        Some(sh) => {
            let _ = writeln!(
                s,
                "shard {sh}: {} jobs (job_id % {} == {})",
                sh.count(plan.n_jobs),
                sh.n,
                sh.k
            );
            Box::new(sh.ids(plan.n_jobs))
        }
        None => Box::new(0..plan.n_jobs),
    };
    let ids: Vec<u64> = ids
        .take(usize::try_from(args.first).unwrap_or(usize::MAX))
        .collect();
    if let Some(&id) = ids.first() {
        let _ = writeln!(s, "{}", mesh_line(&plan, id)?);
    }
    let _ = writeln!(s, "first {} jobs:", ids.len());
    let _ = writeln!(
        s,
        "  {:>8}  {:>11}  {:>20}  {:>6}  {:>8}  {:>9}  overrides",
        "job_id", "realisation", "seed", "n_cars", "n_dof", "n_steps"
    );
    for id in ids {
        let job = plan.job(id)?;
        let overrides: Vec<String> = job
            .params
            .iter()
            .map(|(p, c)| format!("{p}={}", c.text()))
            .collect();
        // The model size and steps from the layout and the track (nothing is stepped); a job
        // whose profile cannot be read here shows `?` (the run reports why).
        let (n_dof, n_steps) = crate::job::validate::job_size(&plan.runnable(&job.spec))
            .map_or(("?".to_string(), "?".to_string()), |(d, n)| {
                (d.to_string(), n.to_string())
            });
        let _ = writeln!(
            s,
            "  {:>8}  {:>11}  {:>20}  {:>6}  {:>8}  {:>9}  {}",
            job.id,
            job.realisation,
            job.seed,
            job.spec.vehicle.n_cars(),
            n_dof,
            n_steps,
            overrides.join(" ")
        );
    }
    Ok(s)
}
