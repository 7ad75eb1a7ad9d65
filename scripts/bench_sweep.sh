#!/usr/bin/env bash
# Sweep benchmarks, measured in one run (called by scripts/bench.sh, or alone):
#  - a 40-job sweep with --batch 1 (every job alone), 4, 8 and the default (auto: 4 lanes below
#    64 jobs), each on 1 and 2 worker threads (target: 2 threads ≥ 1.9× faster),
#    summary.parquet identical across all eight;
#  - the share of the 2-thread wall time spent outside the jobs' time loops (target < 5 %);
#  - peak memory (max RSS) of a 500-job sweep with histories against a 50-job one: bounded, not
#    growing with the job count (rows and histories are streamed to disk as jobs finish).
# Usage: scripts/bench_sweep.sh [--quick]   (--quick: 20-job speed-up sweep, skip 500 jobs)
set -euo pipefail
cd "$(dirname "$0")/.."
QUICK=0
[ "${1:-}" = "--quick" ] && QUICK=1
cargo build --release -p railsweep-sweep --locked --quiet
BIN=$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/release/railsweep
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
N40=$([ $QUICK = 1 ] && echo 10 || echo 20)   # speeds × 2 realisations

# Jobs of the standard size (the default 200 m track, rounded to 199.55 m; ≈ 1.3 s each on one
# core here).
cat > "$TMP/speedup.json" <<JSON
{"base": {"vehicle": "crh380a", "track": "crts2", "speed_kmh": 300,
          "irregularity": {"spectrum": "german_low", "band_m": [1, 50]},
          "dt_s": 1e-4},
 "axes": {"speed_kmh": {"from": 200, "to": $((200 + (N40 - 1) * 10)), "step": 10}},
 "realisations": 2, "seed": 1, "output": {"histories": true}}
JSON
# Small jobs (70 m, dt 2e-4 s, n_sub 2: ≈ 0.2 s each) for the memory runs.
small() {
  cat > "$TMP/mem$1.json" <<JSON
{"base": {"vehicle": "crh380a", "track": "crts2", "speed_kmh": 300,
          "irregularity": {"spectrum": "german_low", "band_m": [1, 50]}, "dt_s": 2e-4,
          "set": {"layout.track_length_m": 70, "layout.rear_wheel_start_m": 5, "layout.lead_in_m": 5,
                  "layout.end_margin_m": 10, "mesh.n_sub": 2}},
 "axes": {"speed_kmh": {"from": 200, "to": 300, "step": 10}},
 "realisations": $2, "seed": 1, "output": {"histories": true, "history_stride": 1}}
JSON
}

timed() { # out_dir jobs sweep [run options] → prints wall seconds and max RSS KiB
  /usr/bin/time -f "%e %M" -o "$TMP/time" "$BIN" run "$3" --out "$1" --jobs "$2" --quiet "${@:4}" || true
  cat "$TMP/time"
}

echo "== sweep: $((N40 * 2)) standard-size jobs (200 m, dt 1e-4 s), 1 vs 2 threads; load before: $(cut -d' ' -f1-3 /proc/loadavg) =="
for b in 1 4 8 default; do
  opt=$([ $b = default ] && echo "" || echo "--batch $b")
  read -r w1 _ < <(timed "$TMP/s1_$b" 1 "$TMP/speedup.json" $opt)
  read -r w2 _ < <(timed "$TMP/s2_$b" 2 "$TMP/speedup.json" $opt)
  cmp -s "$TMP/s1_1/summary.parquet" "$TMP/s1_$b/summary.parquet" && cmp -s "$TMP/s1_1/summary.parquet" "$TMP/s2_$b/summary.parquet" && same=identical || same=DIFFERENT
  python3 - "$TMP/s2_$b/timings.parquet" "$w1" "$w2" "$same" "$b" "$TMP/s1_$b/run.log" "$TMP/s2_$b/run.log" <<'PY'
import sys, pyarrow.parquet as pq
t = pq.read_table(sys.argv[1]).to_pydict()
w1, w2 = float(sys.argv[2]), float(sys.argv[3])
def lanes(log):
    ks = sorted({w[6:] for l in open(log) if l.startswith("batch ") for w in l.split() if w.startswith("lanes=")})
    return "/".join(ks) or "1"
if sys.argv[5] == "default":
    print(f"default lanes: {lanes(sys.argv[6])} on 1 thread, {lanes(sys.argv[7])} on 2")
loop = sum(x for x in t["time_loop_s"] if x is not None)
analysis = sum(x for x in t["analysis_s"] if x is not None)
cap = 2 * w2
print(f"--batch {sys.argv[5]}: 1 thread {w1:.1f} s, 2 threads {w2:.1f} s: speed-up {w1 / w2:.2f}x (target >= 1.9); summary.parquet {sys.argv[4]} to --batch 1 on 1 thread")
print(f"    outside the time loops: {100 * (1 - loop / cap):.1f} % of 2-thread capacity (target < 5 %)")
# Of which: the vibration analysis; with --batch 1 (a job's wall time is its own) the rest of the
# jobs (build, factorisation, summary, writing) and the pool's idle time (its tail, the run's
# start and end).
split = f"analysis {100 * analysis / cap:.1f} %"
if sys.argv[5] == "1":
    wall = sum(t["wall_time_s"])
    split += f", rest of the jobs {100 * (wall - loop - analysis) / cap:.1f} %, pool idle {100 * (1 - wall / cap):.1f} %"
print(f"    of which {split}")
PY
done
if [ $QUICK = 0 ]; then
  small 50 5; small 500 50
  read -r _ m50 < <(timed "$TMP/m50" 2 "$TMP/mem50.json")
  read -r wall500 m500 < <(timed "$TMP/m500" 2 "$TMP/mem500.json")
  echo "== memory: max RSS 55-job sweep $((m50 / 1024)) MiB, 550-job sweep $((m500 / 1024)) MiB (${wall500} s, histories every step) =="
fi
