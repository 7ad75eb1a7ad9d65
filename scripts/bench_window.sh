#!/usr/bin/env bash
# The moving computational window (docs/model.md §7, "Moving window"), measured in one run
# (called by scripts/bench.sh, or alone):
#  1. the standard job (crh380a / crts2 / 300 km/h / a German low 1-50 m profile / dt 1e-4 s,
#     the default layout) on 599.95 m: in the default window (160 m behind, 260 m ahead), on that
#     whole track and on the whole track 100.1 m longer at either end (the converged reference,
#     as in crates/sweep/tests/window.rs): every summary column compared, the largest relative
#     differences, the time-loop times;
#  2. a 2 km measured profile (made with `railsweep irregularity`) run on the whole track and in
#     the window: wall times and the largest differences;
#  3. window runs of 500 m, 1 km and 2 km of that profile: time per metre run (it must be
#     constant within 20 %; the faster of two runs each);
#  4. the 2 km profile with local changes (docs/model.md §7, "Defects"): a 1.3 m CA void at
#     1000 m, a subgrade stiffness step (half the K30 from 1000 m on), and a change of mesh
#     (CRTS I unit slabs from 1000.35 m to 1100.99 m, CRTS II around: docs/model.md §7,
#     "Segments of different meshes"): the window's time loop
#     per step against the defect-free window's (target within 1.25x; runs alternate defect-free
#     and with defects, the faster of two each), and, without --quick, every summary column
#     against the same job on the whole track, and (the converged reference, free of the whole
#     track's end reflections) the change on 1799.2 m of the profile in the window against the
#     whole 1999.4 m track with the same run (target within 0.1 %).
# Usage: scripts/bench_window.sh [--quick] [--changes]
#   --quick: skip the 2 km whole-track runs; --changes: part 4 only.
set -euo pipefail
cd "$(dirname "$0")/.."
QUICK=0
CHANGES_ONLY=0
for a in "$@"; do
  case "$a" in
    --quick) QUICK=1 ;;
    --changes) CHANGES_ONLY=1 ;;
    *) echo "usage: scripts/bench_window.sh [--quick] [--changes]" >&2; exit 2 ;;
  esac
done
# The whole workspace, so that the features match the test command's build (nothing rebuilds).
cargo build --release --workspace --locked --quiet
BIN=${RAILSWEEP_BIN:-$PWD/target/release/railsweep}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; $(date -u +%Y-%m-%dT%H:%MZ)"
"$BIN" irregularity --spectrum german_low --band-m 1 50 --seed 1 --length-m 2000 --dx-m 0.05 \
  --out "$TMP/profile_2km.csv" 2>/dev/null
BIN="$BIN" TMP="$TMP" QUICK="$QUICK" CHANGES_ONLY="$CHANGES_ONLY" python3 - <<'PY'
import json, os, subprocess, time
BIN, TMP, QUICK = os.environ["BIN"], os.environ["TMP"], os.environ["QUICK"] == "1"
CHANGES_ONLY = os.environ["CHANGES_ONLY"] == "1"
# Columns that describe the run, not its response.
SETTINGS = {"wall_time_s", "time_loop_s", "analysis_s", "n_dof", "n_steps", "window_length_m",
            "track_length_m", "window_open_s", "window_close_s", "observation_x_m", "midspan_x_m"}
RAW = lambda k: k.endswith("_acc_max_ms2") and any(l in k for l in ("rail", "slab", "base"))

def run(job, name):
    path = os.path.join(TMP, name + ".json")
    with open(path, "w") as f:
        json.dump(job, f)
    t = time.time()
    o = subprocess.run([BIN, "simulate", "--job", path, "--out", os.path.join(TMP, name),
                        "--summary-json", "-"], capture_output=True, text=True)
    if o.returncode != 0:
        raise SystemExit(f"{name}: {o.stderr}")
    return json.loads(o.stdout), time.time() - t

def differences(a, b):
    rows = []
    for k, va in a.items():
        vb = b.get(k)
        if k in SETTINGS or isinstance(va, bool) or not isinstance(va, (int, float)) \
                or not isinstance(vb, (int, float)):
            continue
        d = 0.0 if va == vb else abs(va - vb) / max(abs(va), 1e-300)
        rows.append((d, k, va, vb))
    return sorted(rows, reverse=True)

def report(title, a, ta, b, tb):
    rows = differences(a, b)
    other = [r for r in rows if not RAW(r[1])]
    print(f"== {title}")
    print(f"whole track: {a['track_length_m']:.2f} m, {a['n_dof']} DOFs, {a['n_steps']} steps, "
          f"time loop {a['time_loop_s']:.2f} s, wall {ta:.2f} s")
    print(f"window:      {b['window_length_m']:.2f} m, {b['n_dof']} DOFs, {b['n_steps']} steps, "
          f"time loop {b['time_loop_s']:.2f} s, wall {tb:.2f} s  (wall speed-up {ta / tb:.1f}x)")
    print(f"{len(rows)} response columns; largest relative difference {rows[0][0]:.2e} ({rows[0][1]}); "
          f"without the raw rail/slab/base acceleration peaks {other[0][0]:.2e} ({other[0][1]})")
    print(f"columns within 0.1 %: {sum(r[0] <= 1e-3 for r in rows)} of {len(rows)}; the largest:")
    for d, k, va, vb in rows[:10]:
        print(f"   {k:42s} {va:12.6g} {vb:12.6g}  {d:.2e}")

# The profile as a function of the absolute position, cut for each track from the same
# realisation (so that extending the track does not change what the wheels meet).
def cut(src, start_m, length_m, name):
    rows = [l for l in open(src).read().split("\n")[1:] if l.strip()]
    i0, n = round(start_m / 0.05), round(length_m / 0.05)
    path = os.path.join(TMP, name)
    with open(path, "w") as f:
        f.write("x_m,eta_m\n" + "".join(f"{k * 0.05:.2f},{rows[i0 + k].split(',')[1]}\n" for k in range(n + 1)))
    return path

def std(extra, window):
    p = cut(os.path.join(TMP, "profile_2km.csv"), 100.1 - extra, 599.95 + 2 * extra + 5, f"std{extra}.csv")
    return {"vehicle": "crh380a", "track": "crts2", "speed_kmh": 300, "irregularity": {"profile_file": p},
            "dt_s": 1e-4, "layout": {"track_length_m": 599.96 + 2 * extra, "rear_wheel_start_m": 20 + extra,
                                     "end_margin_m": 30 + extra, "window": window}}
if not CHANGES_ONLY:
    a, ta = run(std(0.0, "full"), "std_full")
    c, tc = run(std(100.1, "full"), "std_long")
    b, tb = run(std(0.0, {}), "std_window")
    report("standard job on 599.95 m, whole track vs the default window (160 m behind, 260 m ahead)", a, ta, b, tb)
    report("the same, the whole track 100.1 m longer at either end (converged) vs the default window", c, tc, b, tb)
    report("the same, the whole track 100.1 m longer at either end vs the 599.95 m whole track", c, tc, a, ta)

profile = {"profile_file": os.path.join(TMP, "profile_2km.csv")}
prof = {"vehicle": "crh380a", "track": "crts2", "speed_kmh": 300, "irregularity": profile, "dt_s": 1e-4}
runs = {}
if not CHANGES_ONLY:
    # Twice each, interleaved, keeping the faster: the machine is shared and its load varies.
    for rep in range(2):
        for length in (500, 1000, 2000):
            s, t = run(dict(prof, layout={"track_length_m": length, "window": {}}), f"win{length}")
            if length not in runs or s["time_loop_s"] < runs[length][0]["time_loop_s"]:
                runs[length] = (s, t)
    if not QUICK:
        f2, t2 = run(dict(prof, layout={"track_length_m": 2000, "window": "full"}), "full2000")
        report("2 km measured profile, whole track vs the default window", f2, t2, *runs[2000])
    print("== window runs of the 2 km profile: cost per metre run")
    per_m = []
    for length, (s, t) in runs.items():
        # The distance run: the front wheel's travel from its start to the end of the run.
        run_m = s["window_close_s"] * prof["speed_kmh"] / 3.6
        per_m.append(s["time_loop_s"] / run_m)
        print(f"{s['track_length_m']:8.2f} m track, {s['n_dof']} DOFs solved, {s['n_steps']} steps, "
              f"{run_m:7.1f} m run: time loop {s['time_loop_s']:.2f} s ({1e3 * per_m[-1]:.3f} ms/m), wall {t:.2f} s")
    spread = max(per_m) / min(per_m) - 1
    print(f"time per metre: largest/smallest - 1 = {100 * spread:.1f} % (target: within 20 %)")

CHANGES = {
    "void": [{"kind": "ca_mortar", "start_m": 1000.0, "length_m": 1.3, "factor": 0.0}],
    "step": [{"kind": "subgrade", "start_m": 1000.0, "length_m": 999.4, "factor": 0.5}],
}
# The mesh change: 20 CRTS I slabs (100.64 m) between CRTS II, both boundaries on whole
# periods of either side.
SLABS = [("crts2", 0.0), ("crts1", 1000.35), ("crts2", 1100.99)]
NAMES = list(CHANGES) + ["slabs"]

def change_track(name, x0, length_m):
    """The track of change `name` on a track of `length_m` whose positions are `x0` less."""
    if name == "slabs":
        return {"segments": [{"start_m": max(x - x0, 0.0), "track": t} for t, x in SLABS]}
    defects = [dict(d, start_m=d["start_m"] - x0,
                    length_m=min(d["length_m"], length_m - (d["start_m"] - x0))) for d in CHANGES[name]]
    return {"preset": "crts2", "defects": defects}

def with_change(name, window):
    return dict(prof, track=change_track(name, 0.0, 1999.4),
                layout={"track_length_m": 2000, "window": window})
best = {"none": runs[2000]} if 2000 in runs else {}
for rep in range(2):
    for name in NAMES:
        # Alternating: the defect-free window, then the one with the change.
        s, t = run(dict(prof, layout={"track_length_m": 2000, "window": {}}), "win2000")
        if "none" not in best or s["time_loop_s"] < best["none"][0]["time_loop_s"]:
            best["none"] = (s, t)
        s, t = run(with_change(name, {}), f"win2000_{name}")
        if name not in best or s["time_loop_s"] < best[name][0]["time_loop_s"]:
            best[name] = (s, t)
print("== the 2 km profile in the window with local changes: time loop per step")
base = best["none"][0]["time_loop_s"] / best["none"][0]["n_steps"]
print(f"defect-free: {1e3 * base:.4f} ms/step ({best['none'][0]['n_dof']} DOFs)")
for name in NAMES:
    s = best[name][0]
    per = s["time_loop_s"] / s["n_steps"]
    print(f"{name}: {1e3 * per:.4f} ms/step, {per / base:.3f}x the defect-free window (target: within 1.25x)")
if not QUICK:
    for name in NAMES:
        f, tf = run(with_change(name, "full"), f"full2000_{name}")
        report(f"2 km profile with the {name}, whole track vs the default window", f, tf, *best[name])
    # The converged reference: the whole track's own ends reflect what reaches them (on the
    # soft side of the step, what the wheels feel in the last ~300 m of the run), so the window
    # runs on the profile's stretch [100.1, 1899.3] m and the whole track is the full 1999.4 m
    # with the same run (start and end margins 100.1 m longer) and the same sections, as in
    # part 1 (VALIDATION.md §7).
    cut_path = cut(os.path.join(TMP, "profile_2km.csv"), 100.1, 1799.2 + 5, "cut1799.csv")
    for name in NAMES:
        w, tw = run(dict(prof, irregularity={"profile_file": cut_path},
                         track=change_track(name, 100.1, 1799.2),
                         layout={"track_length_m": 1799.21, "window": {}}), f"cut_{name}")
        sections = [{"name": "fastener", "x_m": w["observation_x_m"] + 100.1},
                    {"name": "midspan", "x_m": w["midspan_x_m"] + 100.1}]
        f, tf = run(dict(prof, track=change_track(name, 0.0, 1999.4),
                         layout={"track_length_m": 1999.41, "rear_wheel_start_m": 120.1,
                                 "end_margin_m": 130.1, "window": "full"},
                         vibration={"sections": sections}), f"long_{name}")
        report(f"the {name} on 1799.2 m of the profile in the default window vs the whole 1999.4 m "
               "track with the same run (converged)", f, tf, w, tw)
PY
