#!/usr/bin/env bash
# Benchmarks of railsweep, all measured in one run on this machine (compare within a run only).
#
#  1. The standard job: crh380a / crts2 / 300 km/h / German low disturbance 1–50 m /
#     dt 1e-4 s / default mesh (n_sub 4), Newmark: wall time, steps per second, ns per DOF-step,
#     single thread. Repeated REPEAT times; the best and the median are reported.
#  2. The same job in lock-stepped batches of 1, 2, 4, 8 and 16 lanes (`railsweep run --batch K
#     --jobs 1` on K realisations of it): ns per DOF-step per job, from the jobs' time_loop_s
#     (a lane's share of its batch's steps), against the single run of section 1.
#  3. (scripts/bench_sweep.sh) the sweep benchmarks: the 40-job sweep with --batch 1, 4, 8 and
#     the default batch, each on 1 and 2 threads, share of wall time outside the time loop,
#     peak memory of a 500-job sweep.
#
#  4. the moving window (scripts/bench_window.sh).
#
# Usage: scripts/bench.sh [--quick]   (--quick: one repeat, skip the 500-job memory run)
set -euo pipefail
cd "$(dirname "$0")/.."
QUICK=0
[ "${1:-}" = "--quick" ] && QUICK=1
REPEAT=$([ $QUICK = 1 ] && echo 1 || echo 3)
cargo build --release -p railsweep-sweep --locked --quiet
BIN=${CARGO_TARGET_DIR:-target}/release/railsweep
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(free -g | awk '/Mem/{print $2}') GiB; $(date -u +%Y-%m-%dT%H:%MZ)"
echo "railsweep $($BIN --version | cut -d' ' -f2), commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo
echo "== standard job: crh380a / crts2 / 300 km/h / german_low 1-50 m / dt 1e-4 s / n_sub 4 / newmark =="
results=()
for i in $(seq "$REPEAT"); do
  json=$($BIN simulate --vehicle crh380a --track crts2 --speed-kmh 300 --dt-s 1e-4 --n-sub 4 --method newmark \
    --irregularity '{"spectrum":"german_low","band_m":[1,50]}' --seed 1 --summary-json -)
  results+=("$(python3 -c 'import json,sys; s=json.loads(sys.argv[1]); print(s["time_loop_s"], s["wall_time_s"], s["n_dof"], s["n_steps"])' "$json")")
done
printf '%s\n' "${results[@]}" | python3 -c '
import sys, statistics
rows = [tuple(map(float, l.split())) for l in sys.stdin if l.strip()]
loops = sorted(r[0] for r in rows); walls = sorted(r[1] for r in rows)
n_dof, n_steps = rows[0][2], rows[0][3]
best, med = loops[0], statistics.median(loops)
print(f"n_dof {n_dof:.0f}, n_steps {n_steps:.0f}, runs {len(rows)}")
print(f"time loop: best {best:.3f} s, median {med:.3f} s; whole job (build, factorise, static, loop): best {walls[0]:.3f} s")
print(f"steps per second (best): {n_steps/best:,.0f}")
print(f"ns per DOF-step (best): {best/(n_dof*n_steps)*1e9:.1f}   (median {med/(n_dof*n_steps)*1e9:.1f}; target <= 20)")
'
SINGLE_NS=$(python3 -c 'import sys; r=[tuple(map(float,l.split())) for l in sys.argv[1:]]; print(min(x[0]/(x[2]*x[3])*1e9 for x in r))' "${results[@]}")
echo
echo "== the standard job in lock-stepped batches (railsweep run --batch K --jobs 1, K realisations) =="
TMPB=$(mktemp -d)
trap 'rm -rf "$TMPB"' EXIT
for k in 1 2 4 8 16; do
  cat > "$TMPB/b$k.json" <<JSON
{"base": {"vehicle": "crh380a", "track": "crts2", "speed_kmh": 300, "dt_s": 1e-4,
          "irregularity": {"spectrum": "german_low", "band_m": [1, 50]}},
 "realisations": $k, "seed": 1, "output": {"histories": false}}
JSON
  best=""
  for i in $(seq "$REPEAT"); do
    rm -rf "$TMPB/o$k"
    $BIN run "$TMPB/b$k.json" --out "$TMPB/o$k" --jobs 1 --batch "$k" --quiet
    ns=$(python3 - "$TMPB/o$k" <<'PY'
import sys, pyarrow.parquet as pq
t = pq.read_table(sys.argv[1] + "/timings.parquet").to_pydict()
s = pq.read_table(sys.argv[1] + "/summary.parquet", columns=["n_dof", "n_steps"]).to_pydict()
work = sum(d * n for d, n in zip(s["n_dof"], s["n_steps"]))
print(sum(t["time_loop_s"]) / work * 1e9)
PY
)
    best=$(python3 -c "import sys; v=[float(x) for x in sys.argv[1:] if x]; print(min(v))" $best $ns)
  done
  python3 -c "import sys; k,b,s=int(sys.argv[1]),float(sys.argv[2]),float(sys.argv[3]); print(f'batch {k:2d}: {b:5.2f} ns per DOF-step per job (best of $REPEAT), {s/b:4.2f}x the single run ({s:.2f}); target <= 5 and >= 2x')" "$k" "$best" "$SINGLE_NS"
done
if $BIN run --help >/dev/null 2>&1; then
  bash scripts/bench_sweep.sh $([ $QUICK = 1 ] && echo --quick)
fi
# The moving window: window vs whole track, and the cost per metre of 500 m / 1 km / 2 km runs
# (the 2 km whole-track comparison takes about 25 min on the development machine; --quick skips it).
RAILSWEEP_BIN="$(realpath "$BIN")" bash scripts/bench_window.sh $([ $QUICK = 1 ] && echo --quick)
