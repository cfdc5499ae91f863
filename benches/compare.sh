#!/usr/bin/env bash
# The speed comparison of issues 12 and 25, in one run on one machine:
# tunnelscan's CLI and PDAL stages against their floors taken in the same
# run — `cat`, a durable copy of deviation's output, PDAL's own read + write
# (`translate`) and PDAL carrying four new doubles (`filters.ferry`) — on a
# random-order and a sorted-along-the-alignment file; LAZ in; `run` against a
# bare pass (benches/one_pass.sh on the demo project at about the same point
# count) and the ring fit against a bare pass (benches/rings.sh, a shield
# scan of about the same point count). Ends with issue 25's table in the
# README's form, each ratio from figures of this run, and the host load at
# the start and the end (on a shared host every figure is an upper bound).
#
# usage: benches/compare.sh BUILD_DIR [POINTS] [RUNS]
#   BUILD_DIR  the CMake build directory (holds pdal-plugins/, built against PDAL:
#              cmake -S . -B build -DCMAKE_PREFIX_PATH=/opt/pdal && cmake --build build)
#   POINTS     default 10000000;  RUNS  timed rounds, default 3
# Environment: WARMUP=0 skips the untimed first round (default 1); EXTRAS=0
# leaves out issue 12's and 22's rows that issue 25's table does not use
# (filters.straighten, LAZ out, E57 and PCD reads, registration, peak RSS);
# WORK=dir keeps the files; PDAL=/path/to/pdal (else /opt/pdal/bin/pdal, else
# `pdal` on PATH); TUNNELSCAN=/path (default target/release/tunnelscan:
# `cargo build --release`).
# Needs (installs nothing): GNU time (/usr/bin/time), python3 with numpy,
# laspy and lazrs (the LAZ copy, the shield scan), pye57 and pypcd4 (the E57
# and PCD copies, EXTRAS=1 only), PDAL.
#
# Timing: every command runs once untimed (warm-up, so every input is in the
# page cache), then RUNS rounds of all of them in turn, alternating so that a
# host whose speed drifts slows all alike; each figure is the median over the
# rounds of the wall time and of the CPU time (user + system of the command
# and its children: steadier than wall time on a shared host).
#
# Data: PDAL readers.faux, uniform random points in a 515 m × 10 m × 6 m box
# around a straight alignment along +x at georeferenced coordinates (x ≈ 500 000
# m), LAS 1.4 point format 6, scale 1 mm; the sorted copy is filters.sort on X
# (the alignment's direction), i.e. scan order along the tunnel.
#
# PDAL's `pipeline` streams by default whenever every stage can (PDAL 2.8
# kernels/PipelineKernel.cpp: ExecMode::PreferStream), so the standard-mode
# rows pass --nostream and the stream rows --stream.
#
# Floors, in the same run: `durable copy` writes deviation's output again
# (dd conv=fdatasync: what the durable write alone costs, since the CLI syncs
# its output before renaming it into place), and `ferry` is translate plus the
# four new double dimensions the tunnelstation stage writes, filled by nobody
# (filters.ferry "=>Station, ...": what PDAL itself spends on them). Two
# threads over one cannot go below the share of the durable write, which one
# disk does alone: the bound printed is (copy + (one thread − copy) / 2) / one
# thread.
#
# Issue 25's ratios (targets): deviation / durable copy (≤ 1.3×); run,
# sections only / deviation (≤ 1.2×); run with gauge and map / deviation
# (≤ 1.4×); tunnelstation / ferry, standard and stream (≤ 1.2×); deviation two
# threads / one (≤ 0.6 where the floor allows); LAZ in (≥ 3 M points/s,
# `deviation` laz→las); rings / deviation (≤ 1.2×). Issue 12's and 22's
# (EXTRAS=1): straighten / deviation (≥ 20), a stage's cost over translate
# (≤ 10 %), peak RSS 10 M / 1 M (within 10 %), E57 read ≥ 0.5× the LAS read.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:?usage: $0 BUILD_DIR [POINTS] [RUNS]}" && pwd)
n=${2:-10000000}
runs=${3:-3}
warmup=${WARMUP:-1}
extras=${EXTRAS:-1}
pdal=${PDAL:-}
if [ -z "$pdal" ]; then
  if [ -x /opt/pdal/bin/pdal ]; then pdal=/opt/pdal/bin/pdal; else pdal=pdal; fi
fi
ts=$(realpath "${TUNNELSCAN:-$root/target/release/tunnelscan}")
missing=()
[ -x /usr/bin/time ] || missing+=("GNU time at /usr/bin/time (apt install time)")
command -v "$pdal" >/dev/null || missing+=("PDAL ($pdal; set PDAL=/path/to/pdal)")
[ -x "$ts" ] || missing+=("tunnelscan binary $ts (cargo build --release, or set TUNNELSCAN=)")
[ -e "$build/pdal-plugins/libpdal_plugin_filter_tunnelstation.so" ] ||
  missing+=("the PDAL plugin in $build/pdal-plugins (configure with -DCMAKE_PREFIX_PATH=<PDAL prefix>)")
python3 -c "import numpy, laspy, lazrs" 2>/dev/null || missing+=("python3 numpy + laspy + lazrs (pip install numpy laspy lazrs)")
if [ "$extras" = 1 ]; then
  python3 -c "import pye57, pypcd4" 2>/dev/null || missing+=("python3 pye57 + pypcd4 (pip install pye57 pypcd4; or EXTRAS=0)")
fi
if [ ${#missing[@]} -gt 0 ]; then
  printf 'compare.sh: missing %s\n' "${missing[@]}" >&2
  exit 1
fi
export PDAL_DRIVER_PATH="$build/pdal-plugins"
work=${WORK:-$(mktemp -d)}
[ -n "${WORK:-}" ] || trap 'rm -rf "$work"' EXIT
mkdir -p "$work"
cd "$work"
host_load() { printf '%s UTC, %s cores, %s\n' "$(date -u '+%Y-%m-%d %H:%M')" "$(nproc)" "$(uptime | sed 's/.*load average/load average/')"; }
load_start=$(host_load)
echo "compare.sh: start $load_start" >&2

# The alignment: piles every 5 m along +x (straight, level), and the same line
# as a WKT polyline for filters.straighten (M = 0 at the start: station = x − x0).
x0=500000; y0=4000000; z0=300
python3 - "$x0" "$y0" "$z0" <<'PY'
import sys
x0, y0, z0 = map(float, sys.argv[1:])
with open("piles.csv", "w") as f:
    f.write("station,x,y,z\n")
    for s in range(0, 516, 5):
        f.write(f"{s},{x0 + s},{y0},{z0}\n")
with open("line.wkt", "w") as f:
    f.write(f"LINESTRING ZM ({x0:.0f} {y0:.0f} {z0:.0f} 0, {x0 + 515:.0f} {y0:.0f} {z0:.0f} 0)")
with open("profile.toml", "w") as f:
    f.write('kind = "straight-wall-arch"\n')
PY

make_points() { # count, output
  cat > make.json <<JSON
[{"type": "readers.faux", "mode": "random", "count": $1,
  "bounds": "([$x0,$((x0 + 515))],[$((y0 - 5)),$((y0 + 5))],[$z0,$((z0 + 6))])"},
 {"type": "writers.las", "filename": "$2", "minor_version": 4, "dataformat_id": 6,
  "scale_x": 0.001, "scale_y": 0.001, "scale_z": 0.001,
  "offset_x": "auto", "offset_y": "auto", "offset_z": "auto"}]
JSON
  "$pdal" pipeline make.json
}
echo "compare.sh: making the files ($n points) in $work" >&2
make_points "$n" random.las
cat > sort.json <<JSON
["random.las", {"type": "filters.sort", "dimension": "X"},
 {"type": "writers.las", "filename": "sorted.las", "forward": "all"}]
JSON
"$pdal" pipeline sort.json
python3 - <<'PY'
import laspy
with laspy.open("random.las") as r, laspy.open("random.laz", mode="w", header=r.header,
        laz_backend=laspy.LazBackend.LazrsParallel) as w:
    for chunk in r.chunk_iterator(1_000_000):
        w.write_points(chunk)
PY
if [ "$extras" = 1 ]; then
  make_points 1000000 random_1m.las
  # The same points as E57 (one setup, identity pose) and binary PCD (float64 x y z).
  python3 - <<'PY'
import laspy, numpy as np, pye57
from pypcd4 import PointCloud, Encoding
las = laspy.read("random.las")
xyz = np.column_stack([las.x, las.y, las.z])
e = pye57.E57("random.e57", mode="w")
e.write_scan_raw({"cartesianX": xyz[:, 0], "cartesianY": xyz[:, 1], "cartesianZ": xyz[:, 2],
                  "intensity": las.intensity.astype(np.float32)})
e.close()
PointCloud.from_points(xyz, ("x", "y", "z"), (np.float64,) * 3).save("random.pcd", encoding=Encoding.BINARY)
PY
fi

wkt=$(cat line.wkt)
piles=$work/piles.csv
profile=$work/profile.toml
# readers.las → (stage) → writers.las keeping every dimension, run as a pipeline;
# extra writer options (e.g. offsets for straighten's station/offset coordinates).
pipeline() { # name, input, output, stage JSON or "", writer options or ""
  local stage=${4:+$4, } opts=${5:+, $5}
  echo "[\"$2\", $stage{\"type\": \"writers.las\", \"filename\": \"$3\", \"forward\": \"all\", \"extra_dims\": \"all\"$opts}]" > "$1.json"
}
# The timed commands, one "name<TAB>shell command" a line, in the order each
# round runs them: a durable copy follows the deviation whose output it copies.
: > commands.tsv
cmd() { printf '%s\t%s\n' "$1" "$2" >> commands.tsv; }
dev_of() { echo "$ts deviation --piles $piles --profile $profile --scan $1 --out $2 --quiet > /dev/null"; }
for order in random sorted; do
  pipeline "translate_$order" "$order.las" out.las ""
  pipeline "straighten_$order" "$order.las" out.las "{\"type\": \"filters.straighten\", \"polyline\": \"$wkt\"}" \
    '"offset_x": "auto", "offset_y": "auto", "offset_z": "auto"'
  pipeline "station_$order" "$order.las" out.las \
    "{\"type\": \"filters.tunnelstation\", \"piles\": \"$piles\", \"profile\": \"$profile\"}"
  pipeline "ferry_$order" "$order.las" out.las \
    '{"type": "filters.ferry", "dimensions": "=>Station, =>Lateral, =>Vertical, =>Deviation"}'
  cmd "cat $order" "cat $order.las > /dev/null"
  cmd "deviation 1-thread $order" "RAYON_NUM_THREADS=1 $(dev_of "$order.las" dev.las)"
  cmd "deviation $order" "$(dev_of "$order.las" dev.las)"
  cmd "durable copy $order" "dd if=dev.las of=copy.las bs=4M conv=fdatasync status=none"
  cmd "translate $order" "$pdal pipeline translate_$order.json --nostream"
  cmd "translate --stream $order" "$pdal pipeline translate_$order.json --stream"
  cmd "ferry $order" "$pdal pipeline ferry_$order.json --nostream"
  cmd "ferry --stream $order" "$pdal pipeline ferry_$order.json --stream"
  cmd "tunnelstation $order" "$pdal pipeline station_$order.json --nostream"
  cmd "tunnelstation --stream $order" "$pdal pipeline station_$order.json --stream"
  if [ "$extras" = 1 ]; then cmd "straighten $order" "$pdal pipeline straighten_$order.json --nostream"; fi
done
cmd "cat laz" "cat random.laz > /dev/null"
cmd "deviation laz→las" "$(dev_of random.laz dev.las)"
if [ "$extras" = 1 ]; then
  pairs="id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z;a,500000,4000000,300,500010,4000002,301;b,500500,4000000,300,500510,4000002,301;c,500250,4000005,306,500260,4000007,307;d,500100,3999995,302,500110,3999997,303"
  pipeline transformation random.las out.las "{\"type\": \"filters.transformation\", \"matrix\": \"1 0 0 10 0 1 0 2 0 0 1 1 0 0 0 1\"}"
  pipeline register random.las out.las "{\"type\": \"filters.tunnelregister\", \"pairs\": \"$pairs\"}"
  cmd "deviation las→laz" "$(dev_of random.las dev.laz)"
  cmd "deviation laz→laz" "$(dev_of random.laz dev.laz)"
  cmd "deviation e57" "$(dev_of random.e57 dev.las)"
  cmd "deviation pcd" "$(dev_of random.pcd dev.las)"
  cmd "transformation random" "$pdal pipeline transformation.json"
  cmd "tunnelregister random" "$pdal pipeline register.json"
fi

# Warm-up, then RUNS rounds of every command in turn; medians of wall and CPU.
python3 - "$runs" "$warmup" <<'PY'
import json, os, statistics, subprocess, sys, time
runs, warmup = int(sys.argv[1]), sys.argv[2] == "1"
cmds = [line.rstrip("\n").split("\t", 1) for line in open("commands.tsv")]

def timed(name, cmd):
    before, t0 = os.times(), time.perf_counter()
    p = subprocess.run(["bash", "-c", cmd], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wall, after = time.perf_counter() - t0, os.times()
    if p.returncode != 0:
        sys.exit(f"compare.sh: {name} failed ({cmd}):\n{p.stderr.decode(errors='replace')}")
    return wall, (after.children_user - before.children_user) + (after.children_system - before.children_system)

rounds = ([("warm-up", False)] if warmup else []) + [(f"round {k + 1}/{runs}", True) for k in range(runs)]
got = {name: [] for name, _ in cmds}
for label, keep in rounds:
    t0 = time.perf_counter()
    for name, cmd in cmds:
        r = timed(name, cmd)
        if keep:
            got[name].append(r)
    print(f"compare.sh: {label}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
med = statistics.median
json.dump({name: {"wall": med(w for w, _ in rs), "cpu": med(c for _, c in rs),
                  "walls": [w for w, _ in rs], "cpus": [c for _, c in rs]} for name, rs in got.items()},
          open("times.json", "w"), indent=1)
PY

rss() { # input → peak RSS in MB of deviation on it
  /usr/bin/time -v "$ts" deviation --piles "$piles" --profile "$profile" --scan "$1" --out dev.las --quiet \
    2> time.txt > /dev/null
  awk -F: '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' time.txt
}
rss_1m=0 rss_n=0
if [ "$extras" = 1 ]; then
  rss_1m=$(rss random_1m.las)
  rss_n=$(rss random.las)
fi

# `run` on the demo project at about n points (the demo's 1° step gives
# 2.8 M; points go with 1 / step²), and the ring fit on a shield scan of about
# n points (rings.sh's 20 000 points per ring): both alternate their own
# commands in rounds, RUNS of them after a warm-up.
step=$(python3 -c "print(f'{(2.8e6 / $n) ** 0.5:.2f}')")
rings=$(( (n + 10000) / 20000 ))
[ "$rings" -ge 1 ] || rings=1
echo "compare.sh: benches/one_pass.sh at step $step°" >&2
RUNS=$runs "$root/benches/one_pass.sh" "$ts" "$step" > one_pass.md
echo "compare.sh: benches/rings.sh with $rings rings" >&2
RUNS=$runs POINTS_PER_RING=20000 "$root/benches/rings.sh" "$ts" "$rings" > rings.md
load_end=$(host_load)

python3 - "$n" "$runs" "$extras" "$rss_1m" "$rss_n" "$load_start" "$load_end" <<'PY'
import json, sys, platform, os
n, runs, extras = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "1"
rss1, rssn, load_start, load_end = float(sys.argv[4]), float(sys.argv[5]), sys.argv[6], sys.argv[7]
times = json.load(open("times.json"))
t = {k: v["wall"] for k, v in times.items()}
c = {k: v["cpu"] for k, v in times.items()}

def table(path):
    """The one data row of a Markdown table, by column name."""
    rows = [[x.strip() for x in l.strip().strip("|").split("|")] for l in open(path) if l.startswith("|")]
    return dict(zip(rows[0], rows[2]))

def pair(text):
    """'1.23 / 4.56' → (1.23, 4.56)"""
    a, b = text.split("/")
    return float(a), float(b.strip())

one, ring = table("one_pass.md"), table("rings.md")
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
print(f"# benches/compare.sh, {n:,} points, {os.cpu_count()} cores ({cpu}), medians of {runs} rounds")
print(f"# host at the start: {load_start}\n# host at the end:   {load_end}\n")
print("| job | random: wall / CPU (s) | sorted: wall / CPU (s) |")
print("|---|---|---|")
jobs = ["cat", "deviation", "deviation 1-thread", "durable copy", "translate", "translate --stream",
        "ferry", "ferry --stream", "tunnelstation", "tunnelstation --stream"] + (["straighten"] if extras else [])
for job in jobs:
    print(f"| {job} | " + " | ".join(f"{t[f'{job} {o}']:.2f} / {c[f'{job} {o}']:.2f}" for o in ("random", "sorted")) + " |")
print("\n| LAZ and other reads | wall / CPU (s) | M points/s (wall) |")
print("|---|---|---|")
for job in ["cat laz", "deviation laz→las"] + (["deviation las→laz", "deviation laz→laz", "deviation e57",
        "deviation pcd", "transformation random", "tunnelregister random"] if extras else []):
    print(f"| {job} | {t[job]:.2f} / {c[job]:.2f} | {n / max(t[job], 1e-9) / 1e6:.2f} |")
print("\n`run` against `deviation` (benches/one_pass.sh, the demo project):\n")
print(open("one_pass.md").read())
print("`rings` against `deviation` (benches/rings.sh, a shield scan):\n")
print(open("rings.md").read())

if extras:
    print("| issue 12 and 22 ratios (target) | random | sorted |")
    print("|---|---|---|")
    def row(name, f):
        print(f"| {name} | {f('random')} | {f('sorted')} |")
    row("straighten / deviation (≥ 20×)", lambda o: f"{t['straighten ' + o] / t['deviation ' + o]:.1f}×")
    row("bound: straighten / durable copy of deviation's output", lambda o: f"{t['straighten ' + o] / t['durable copy ' + o]:.1f}×")
    for stage, base in [("straighten", "translate"), ("tunnelstation", "translate"),
                        ("tunnelstation --stream", "translate --stream"),
                        ("ferry", "translate"), ("ferry --stream", "translate --stream")]:
        row(f"{stage} adds to {base} (≤ +10 %)",
            lambda o: f"{100 * (t[stage + ' ' + o] - t[base + ' ' + o]) / t[base + ' ' + o]:+.0f} %")
    print(f"| E57 read / LAS read (≥ 0.5×) | {t['deviation random'] / t['deviation e57']:.2f}× | |")
    print(f"| PCD read / LAS read | {t['deviation random'] / t['deviation pcd']:.2f}× | |")
    print(f"\npeak RSS of deviation: {rss1:.0f} MB at 1 M points, {rssn:.0f} MB at {n / 1e6:.0f} M points "
          f"({100 * (rssn - rss1) / rss1:+.0f} %; target within 10 %)\n")

# Issue 25's table, in the README's form.
def met(ok):
    return "met" if ok else "missed"
R = ("random", "sorted")
dev_copy = [t[f"deviation {o}"] / t[f"durable copy {o}"] for o in R]
sec_w, sec_c = pair(one["sections only / deviation: wall / CPU"])
run_w, run_c = pair(one["run / deviation: wall / CPU"])
stage = {(o, m): (t[f"tunnelstation{m} {o}"] / t[f"ferry{m} {o}"], c[f"tunnelstation{m} {o}"] / c[f"ferry{m} {o}"])
         for o in R for m in ("", " --stream")}
threads = [t[f"deviation {o}"] / t[f"deviation 1-thread {o}"] for o in R]
floor = [(t[f"durable copy {o}"] + (t[f"deviation 1-thread {o}"] - t[f"durable copy {o}"]) / 2) / t[f"deviation 1-thread {o}"] for o in R]
laz = n / t["deviation laz→las"] / 1e6
ring_w, ring_c = float(ring["wall ratio"]), float(ring["CPU ratio"])
print(f"Issue 25's table: benches/compare.sh, {n / 1e6:g} M points, medians of {runs} rounds; "
      f"host {load_start}; at the end {load_end}. Wall-time ratios, CPU-time ratios in brackets.\n")
print(f"| ratio, {n / 1e6:g} M points, random / sorted order | measured | target | wall time |")
print("|---|---|---|---|")
print(f"| `deviation` / durable copy of its output (`dd conv=fdatasync`) | {dev_copy[0]:.2f}× / {dev_copy[1]:.2f}× "
      f"(copy {t['durable copy random']:.2f} / {t['durable copy sorted']:.2f} s) | ≤ 1.3× | {met(max(dev_copy) <= 1.3)} |")
print(f"| `run`, sections only / `deviation` | {sec_w:.2f}× ({sec_c:.2f}×), demo scan of {one['points']} points "
      f"| ≤ 1.2× | {met(sec_w <= 1.2)} |")
print(f"| `run`, with gauge and unrolled map / `deviation` | {run_w:.2f}× ({run_c:.2f}×), the same scan | ≤ 1.4× "
      f"| {met(run_w <= 1.4)} |")
print("| `filters.tunnelstation` / `filters.ferry` (four doubles), standard / stream | " +
      "; ".join(f"{o} {stage[(o, '')][0]:.2f}× / {stage[(o, ' --stream')][0]:.2f}× "
                f"({stage[(o, '')][1]:.2f}× / {stage[(o, ' --stream')][1]:.2f}×)" for o in R) +
      f" | ≤ 1.2× | {met(max(v[0] for v in stage.values()) <= 1.2)} |")
print(f"| two threads / one thread, `deviation` | {threads[0]:.2f} / {threads[1]:.2f} "
      f"(floor with the durable write serial: {floor[0]:.2f} / {floor[1]:.2f}) | ≤ 0.6 where the floor allows; else show the floor "
      f"| {met(all(th <= max(0.6, fl) for th, fl in zip(threads, floor)))} |")
print(f"| LAZ in (points/s) | {laz:.2f} M/s (`deviation` laz→las, {t['deviation laz→las']:.2f} s) | ≥ 3 M/s | {met(laz >= 3)} |")
print(f"| `rings` fit over a shield scan / `deviation` of the same scan | {ring_w:.2f}× ({ring_c:.2f}×), "
      f"{ring['points']} points | ≤ 1.2× | {met(ring_w <= 1.2)} |")
PY
