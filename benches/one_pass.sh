#!/usr/bin/env bash
# `tunnelscan run` against a bare `tunnelscan deviation` pass over the same
# scan: the workflow reads the scan once (plus a strided ICP sample), so its
# time should stay near the bare pass (issue 25: sections only within 1.2x,
# with the gauge and the unrolled map within 1.4x). Generates the demo project
# at scan densities STEPS (degrees: 1.5 gives ~1.2 M points, 1.0 the demo's
# 2.8 M, 0.5 ~11 M; points ~ 2.8 M / step^2), turns ICP off (the ratio is
# about the pass; ICP time is reported by `run` itself), drops the second
# epoch (its scan is a second pass), writes the registered scan once, then
# times RUNS rounds after one warm-up round, each round one of each,
# alternating so that a host whose speed drifts slows all alike:
#   deviation --scan registered.las        (one read, one write)
#   run, sections only                     (the project without [monitoring],
#                                           [gauge], [unroll]: sweep, pairs,
#                                           one pass with 27 sections, report)
#   run tunnel.toml                        (the same plus the gauge and the
#                                           unrolled map)
# and prints medians: wall time, CPU time (user + system, steadier on a shared
# host) and, from the full run's progress lines, how its wall time splits into
# the pass and the fixed work after it (gauge, map, 27 section sheets as SVG,
# CSV and DXF, report, syncing and moving the outputs into place).
# benches/compare.sh calls this for its `run` rows and reads the table by its
# column names.
# Usage: benches/one_pass.sh [TUNNELSCAN] [STEPS...]   (RUNS=5 by default)
# Needs: python3, a release build (cargo build --release).
set -euo pipefail
BIN=${1:-target/release/tunnelscan}
shift || true
STEPS=${*:-1.5 0.5}
RUNS=${RUNS:-5}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
printf '| scan step | points | deviation wall / CPU (s) | run, sections only: wall / CPU (s) | run: wall / CPU (s) | run: pass + after (s) | sections only / deviation: wall / CPU | run / deviation: wall / CPU |\n|---|---|---|---|---|---|---|---|\n'
for step in $STEPS; do
    d="$WORK/demo-$step"
    "$BIN" demo --out "$d" --step-deg "$step" --quiet > /dev/null
    sed -i 's/^icp *= *true/icp = false/' "$d/input/tunnel.toml"
    # One epoch: the ratio is about one scan's pass (the demo's second epoch
    # is a second scan, a second pass); the gauge and the map stay.
    sed -i '/^\[\[epochs\]\]/,/^\[monitoring\]/{/^\[monitoring\]/!d}' "$d/input/tunnel.toml"
    # Sections only: the same project without the monitoring, the gauge and
    # the map (the demo writes them last, [monitoring] first of them).
    sed '/^\[monitoring\]/,$d' "$d/input/tunnel.toml" > "$d/input/sections.toml"
    "$BIN" run "$d/input/tunnel.toml" --out "$d/once" --registered --quiet > "$d/once.json"
    python3 - "$BIN" "$d" "$step" "$RUNS" <<'EOF'
import json, os, statistics, subprocess, sys, time
bin, d, step, runs = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
points = json.load(open(f"{d}/once.json"))["points"]
deviation = [bin, "deviation", "--piles", f"{d}/input/piles.csv", "--profile", f"{d}/input/profile.toml",
             "--scan", f"{d}/once/registered.las", "--out", f"{d}/dev.las", "--quiet"]
# Without --quiet, run prints "[k/n] ..." as each step starts (stderr is not
# a terminal here, so no progress bar): the pass is step 3.
run = [bin, "run", f"{d}/input/tunnel.toml", "--out", f"{d}/run"]
sections = [bin, "run", f"{d}/input/sections.toml", "--out", f"{d}/sections", "--quiet"]

def timed(cmd):
    before = os.times()
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    marks = {}
    for line in p.stderr:
        text = line.decode(errors="replace")
        for k in ("[3/", "[4/", "[5/"):
            if k in text and k not in marks:
                marks[k] = time.perf_counter() - t0
    if p.wait() != 0:
        sys.exit(f"one_pass.sh: {' '.join(cmd)} failed")
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return wall, cpu, marks

timed(deviation), timed(sections), timed(run)  # warm-up
rows = {"deviation": [], "sections": [], "run": []}
for _ in range(runs):
    rows["deviation"].append(timed(deviation))
    rows["sections"].append(timed(sections))
    rows["run"].append(timed(run))
med = lambda xs: statistics.median(xs)
dw, dc = med([r[0] for r in rows["deviation"]]), med([r[1] for r in rows["deviation"]])
sw, sc = med([r[0] for r in rows["sections"]]), med([r[1] for r in rows["sections"]])
rw, rc = med([r[0] for r in rows["run"]]), med([r[1] for r in rows["run"]])
after_pass = [r[0] - r[2]["[4/"] for r in rows["run"] if "[4/" in r[2]]
passes = [r[2]["[4/"] - r[2]["[3/"] for r in rows["run"] if "[3/" in r[2] and "[4/" in r[2]]
split = f"{med(passes):.2f} + {med(after_pass):.2f}" if passes else "-"
print(f"| {step}° | {points:,} | {dw:.2f} / {dc:.2f} | {sw:.2f} / {sc:.2f} | {rw:.2f} / {rc:.2f} | {split} "
      f"| {sw / dw:.2f} / {sc / dc:.2f} | {rw / dw:.2f} / {rc / dc:.2f} |")
EOF
done
