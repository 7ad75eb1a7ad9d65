//! The outputs read back: with the `parquet` crate (column names, types, nullability,
//! values, compression, key-value metadata) and with real pyarrow, polars and DuckDB
//! (`scripts/check_outputs.py`). A failed job is a row with its error and null summaries.

use std::fs::File;
use std::path::Path;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type, UInt64Type};
use arrow_array::{Array, RecordBatch};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use serde_json::Value;

use crate::common::*;

/// The batch (one, concatenated), the key-value metadata, and whether every chunk is zstd.
fn read(path: &Path) -> (RecordBatch, Vec<(String, String)>, bool) {
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let meta = b.metadata().clone();
    let kv = meta
        .file_metadata()
        .key_value_metadata()
        .map(|v| {
            v.iter()
                .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let zstd = meta
        .row_groups()
        .iter()
        .flat_map(|rg| rg.columns())
        .all(|c| matches!(c.compression(), Compression::ZSTD(_)));
    let batches: Vec<RecordBatch> = b.build().unwrap().map(|r| r.unwrap()).collect();
    assert_eq!(batches.len(), 1, "small files hold one batch");
    (batches[0].clone(), kv, zstd)
}

fn kv<'a>(kv: &'a [(String, String)], key: &str) -> &'a str {
    kv.iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .unwrap_or_else(|| panic!("no metadata `{key}`"))
}

#[test]
fn outputs_read_back_with_names_types_and_failed_rows() {
    let dir = TempDir::new("readers");
    // Written as text: the axes keep the order of the file (a `json!` map would sort them).
    let sweep = format!(
        r#"{{"base": {},
            "axes": {{"speed_kmh": [300, 350], "layout.track_length_m": [70, 50], "mesh.n_sub": [2],
                      "irregularity": [{{"spectrum": "german_low", "band_m": [1, 50]}}]}},
            "seed": 99,
            "output": {{"history_stride": 5, "history_channels": ["contact_force_w1_kn", "rail_disp_mm"],
                        "history_precision": "f32"}}}}"#,
        base_job()
    );
    let file = dir.join("sweep.json");
    std::fs::write(&file, sweep).unwrap();
    let out = dir.join("out");
    // Jobs 1 and 3 (a 50 m track) fail in the runner: exit 1, the other jobs are written.
    run_sweep(dir.path(), &file, &out, &[], 1);
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();

    let (s, meta, zstd) = read(&out.join("summary.parquet"));
    assert!(zstd, "summary.parquet: every column chunk zstd");
    assert_eq!(kv(&meta, "railsweep_version"), env!("CARGO_PKG_VERSION"));
    assert_eq!(kv(&meta, "sweep_hash"), manifest["sweep_hash"].as_str().unwrap());
    assert_eq!(kv(&meta, "n_jobs"), "4");
    let schema = s.schema();
    let lead: Vec<(&str, &DataType, bool)> = schema
        .fields()
        .iter()
        .take(9)
        .map(|f| (f.name().as_str(), f.data_type(), f.is_nullable()))
        .collect();
    assert_eq!(
        lead,
        vec![
            ("job_id", &DataType::UInt64, false),
            ("status", &DataType::Utf8, false),
            ("error", &DataType::Utf8, true),
            ("seed", &DataType::UInt64, false),
            ("realisation", &DataType::UInt32, false),
            ("speed_kmh", &DataType::Float64, true),
            ("layout.track_length_m", &DataType::Float64, true),
            ("mesh.n_sub", &DataType::UInt64, true),
            ("irregularity", &DataType::Utf8, true),
        ]
    );
    let ty = |name: &str| schema.field_with_name(name).map(|f| f.data_type().clone()).ok();
    assert_eq!(ty("contact_force_max_kn"), Some(DataType::Float64));
    assert_eq!(ty("rail_disp_max_mm"), Some(DataType::Float64));
    assert_eq!(ty("n_steps"), Some(DataType::UInt64));
    assert_eq!(ty("contact_loss_count"), Some(DataType::UInt64));
    assert_eq!(ty("wall_time_s"), None, "timings stay out of summary.parquet");
    assert_eq!(ty("time_loop_s"), None, "timings stay out of summary.parquet");

    let col = |name: &str| s.column_by_name(name).unwrap().clone();
    assert_eq!(col("job_id").as_primitive::<UInt64Type>().values(), &[0, 1, 2, 3]);
    let status = col("status");
    let status: Vec<&str> = status.as_string::<i32>().iter().map(|v| v.unwrap()).collect();
    assert_eq!(status, ["ok", "failed", "ok", "failed"]);
    let error = col("error");
    let error = error.as_string::<i32>();
    assert!(error.is_null(0) && error.is_null(2));
    assert!(error.value(1).contains("track_length_m"), "{}", error.value(1));
    assert_eq!(
        col("speed_kmh").as_primitive::<Float64Type>().values(),
        &[300.0, 300.0, 350.0, 350.0]
    );
    let irr = col("irregularity");
    let irr: Vec<&str> = irr.as_string::<i32>().iter().map(|v| v.unwrap()).collect();
    assert_eq!(irr, ["german_low[1-50m]"; 4]);
    let fmax = col("contact_force_max_kn");
    let (fmax, p0) = (fmax.as_primitive::<Float64Type>(), col("p0_kn"));
    let p0 = p0.as_primitive::<Float64Type>();
    assert!(fmax.is_null(1) && fmax.is_null(3) && p0.is_null(1));
    for i in [0, 2] {
        assert!(
            fmax.value(i) > p0.value(i) && p0.value(i) > 0.0,
            "row {i}: max {} p0 {}",
            fmax.value(i),
            p0.value(i)
        );
    }

    // Histories: only the ok jobs, the chosen channels in f32, every 5th step.
    let files: Vec<String> = history_files(&out)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, ["job_000000.parquet", "job_000002.parquet"]);
    for id in [0u64, 2] {
        let (h, meta, zstd) = read(&out.join(format!("histories/job_{id:06}.parquet")));
        assert!(zstd);
        assert_eq!(kv(&meta, "job_id"), id.to_string());
        assert_eq!(kv(&meta, "sweep_hash"), manifest["sweep_hash"].as_str().unwrap());
        let fields: Vec<(&str, &DataType)> = h
            .schema_ref()
            .fields()
            .iter()
            .map(|f| (f.name().as_str(), f.data_type()))
            .collect();
        assert_eq!(
            fields,
            vec![
                ("job_id", &DataType::UInt64),
                ("t_s", &DataType::Float64),
                ("x_front_m", &DataType::Float64),
                ("contact_force_w1_kn", &DataType::Float32),
                ("rail_disp_mm", &DataType::Float32),
            ]
        );
        assert!(h.num_rows() > 10);
        assert!(h
            .column(0)
            .as_primitive::<UInt64Type>()
            .values()
            .iter()
            .all(|&v| v == id));
        let t = h.column(1).as_primitive::<Float64Type>().values();
        // A stride of 5 steps of 2e-4 s: 1e-3 s apart (to rounding of the step times).
        assert!(
            t.windows(2).all(|w| ((w[1] - w[0]) - 1e-3).abs() < 1e-9),
            "t_s steps"
        );
        let f = h.column(3).as_primitive::<Float32Type>().values();
        assert!(
            f.iter().all(|v| v.is_finite() && *v > 0.0),
            "wheel 1 contact force in kN, positive"
        );
    }

    let (t, _, _) = read(&out.join("timings.parquet"));
    assert_eq!(t.schema_ref().field(1).name(), "wall_time_s");
    assert_eq!(t.num_rows(), 4);

    // pyarrow, polars and DuckDB read the folder as one dataset and join on job_id.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/check_outputs.py");
    let py = std::process::Command::new("python3")
        .arg(&script)
        .arg(&out)
        .output();
    let py = py.unwrap_or_else(|e| panic!("python3 not runnable ({e}); run scripts/setup.sh"));
    assert!(
        py.status.success(),
        "scripts/check_outputs.py failed (if pyarrow, polars or duckdb are missing, run scripts/setup.sh):\n{}{}",
        String::from_utf8_lossy(&py.stdout),
        String::from_utf8_lossy(&py.stderr)
    );
}
