#!/usr/bin/env bash
# The speed comparison of issue 12, in one run on one machine: tunnelscan's CLI
# and PDAL stages against `cat`, PDAL's own read + write (`translate`) and
# PDAL's `filters.straighten`, on a random-order and a sorted-along-the-
# alignment 10 M-point file, timed with hyperfine (medians of 3 runs); then
# LAZ in/out of the CLI, the register stage against filters.transformation,
# and the peak RSS of `tunnelscan deviation` at 1 M and 10 M points.
#
# usage: benches/compare.sh BUILD_DIR [POINTS] [RUNS]
#   BUILD_DIR  the CMake build directory (holds pdal-plugins/, built against PDAL:
#              cmake -S . -B build -DCMAKE_PREFIX_PATH=/opt/pdal && cmake --build build)
#   POINTS     default 10000000;  RUNS  hyperfine runs per command, default 3
# Needs (installs nothing): hyperfine, GNU time (/usr/bin/time), python3 with
# laspy and lazrs (to write the LAZ copy), PDAL (PDAL=/path/to/pdal, else
# /opt/pdal/bin/pdal, else `pdal` on PATH) and the release binary
# (TUNNELSCAN=/path, default target/release/tunnelscan: `cargo build --release`).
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
# (filters.ferry "=>Station, ...": what PDAL itself spends on them).
#
# Ratios printed (issue 12 targets):
#   straighten / deviation        CLI speed-up over filters.straighten (≥ 20)
#   straighten / durable copy     the most that speed-up can be with a durable write
#   stage adds to translate       (stage − translate) / translate, same mode (≤ 10 %)
#   deviation 2 threads / 1       wall time with both cores over RAYON_NUM_THREADS=1 (≤ 0.6)
#   LAZ in                        points/s of `deviation` reading LAZ (≥ 3 M/s)
#   peak RSS 10 M / 1 M           of `deviation` (within 10 %)
#   E57 / PCD read                points/s of `deviation` on the same points as
#                                 E57 (pye57) and binary PCD (pypcd4) against the
#                                 LAS file (E57 ≥ 0.5×; issue 22)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:?usage: $0 BUILD_DIR [POINTS] [RUNS]}" && pwd)
n=${2:-10000000}
runs=${3:-3}
pdal=${PDAL:-}
if [ -z "$pdal" ]; then
  if [ -x /opt/pdal/bin/pdal ]; then pdal=/opt/pdal/bin/pdal; else pdal=pdal; fi
fi
ts=${TUNNELSCAN:-$root/target/release/tunnelscan}
missing=()
command -v hyperfine >/dev/null || missing+=("hyperfine (apt install hyperfine)")
[ -x /usr/bin/time ] || missing+=("GNU time at /usr/bin/time (apt install time)")
command -v "$pdal" >/dev/null || missing+=("PDAL ($pdal; set PDAL=/path/to/pdal)")
[ -x "$ts" ] || missing+=("tunnelscan binary $ts (cargo build --release, or set TUNNELSCAN=)")
[ -e "$build/pdal-plugins/libpdal_plugin_filter_tunnelstation.so" ] ||
  missing+=("the PDAL plugin in $build/pdal-plugins (configure with -DCMAKE_PREFIX_PATH=<PDAL prefix>)")
python3 -c "import laspy, lazrs" 2>/dev/null || missing+=("python3 laspy + lazrs (pip install laspy lazrs)")
python3 -c "import pye57, pypcd4" 2>/dev/null || missing+=("python3 pye57 + pypcd4 (pip install pye57 pypcd4)")
if [ ${#missing[@]} -gt 0 ]; then
  printf 'compare.sh: missing %s\n' "${missing[@]}" >&2
  exit 1
fi
export PDAL_DRIVER_PATH="$build/pdal-plugins"
work=${WORK:-$(mktemp -d)}
[ -n "${WORK:-}" ] || trap 'rm -rf "$work"' EXIT
mkdir -p "$work"
cd "$work"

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
echo "making the files ($n points) in $work" >&2
make_points "$n" random.las
make_points 1000000 random_1m.las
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

wkt=$(cat line.wkt)
piles=$work/piles.csv
profile=$work/profile.toml
# readers.las → (stage) → writers.las keeping every dimension, run as a pipeline;
# extra writer options (e.g. offsets for straighten's station/offset coordinates).
pipeline() { # name, input, output, stage JSON or "", writer options or ""
  local stage=${4:+$4, } opts=${5:+, $5}
  echo "[\"$2\", $stage{\"type\": \"writers.las\", \"filename\": \"$3\", \"forward\": \"all\", \"extra_dims\": \"all\"$opts}]" > "$1.json"
}
pairs="id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z;a,500000,4000000,300,500010,4000002,301;b,500500,4000000,300,500510,4000002,301;c,500250,4000005,306,500260,4000007,307;d,500100,3999995,302,500110,3999997,303"
cmds=()
for order in random sorted; do
  pipeline "translate_$order" "$order.las" out.las ""
  pipeline "straighten_$order" "$order.las" out.las "{\"type\": \"filters.straighten\", \"polyline\": \"$wkt\"}" \
    '"offset_x": "auto", "offset_y": "auto", "offset_z": "auto"'
  pipeline "station_$order" "$order.las" out.las \
    "{\"type\": \"filters.tunnelstation\", \"piles\": \"$piles\", \"profile\": \"$profile\"}"
  pipeline "ferry_$order" "$order.las" out.las \
    '{"type": "filters.ferry", "dimensions": "=>Station, =>Lateral, =>Vertical, =>Deviation"}'
  dev="$ts deviation --piles $piles --profile $profile --scan $order.las --out dev.las --quiet"
  cmds+=(-n "cat $order" "cat $order.las > /dev/null"
         -n "deviation $order" "$dev > /dev/null"
         -n "deviation 1-thread $order" "RAYON_NUM_THREADS=1 $dev > /dev/null"
         -n "durable copy $order" "dd if=dev.las of=copy.las bs=4M conv=fdatasync status=none"
         -n "translate $order" "$pdal pipeline translate_$order.json --nostream"
         -n "translate --stream $order" "$pdal pipeline translate_$order.json --stream"
         -n "straighten $order" "$pdal pipeline straighten_$order.json --nostream"
         -n "tunnelstation $order" "$pdal pipeline station_$order.json --nostream"
         -n "tunnelstation --stream $order" "$pdal pipeline station_$order.json --stream"
         -n "ferry $order" "$pdal pipeline ferry_$order.json --nostream"
         -n "ferry --stream $order" "$pdal pipeline ferry_$order.json --stream")
done
pipeline transformation random.las out.las "{\"type\": \"filters.transformation\", \"matrix\": \"1 0 0 10 0 1 0 2 0 0 1 1 0 0 0 1\"}"
pipeline register random.las out.las "{\"type\": \"filters.tunnelregister\", \"pairs\": \"$pairs\"}"
cmds+=(-n "cat laz" "cat random.laz > /dev/null"
       -n "deviation laz→las" "$ts deviation --piles $piles --profile $profile --scan random.laz --out dev.las --quiet > /dev/null"
       -n "deviation las→laz" "$ts deviation --piles $piles --profile $profile --scan random.las --out dev.laz --quiet > /dev/null"
       -n "deviation laz→laz" "$ts deviation --piles $piles --profile $profile --scan random.laz --out dev.laz --quiet > /dev/null"
       -n "deviation e57" "$ts deviation --piles $piles --profile $profile --scan random.e57 --out dev.las --quiet > /dev/null"
       -n "deviation pcd" "$ts deviation --piles $piles --profile $profile --scan random.pcd --out dev.las --quiet > /dev/null"
       -n "transformation random" "$pdal pipeline transformation.json"
       -n "tunnelregister random" "$pdal pipeline register.json")
hyperfine --runs "$runs" --export-json times.json "${cmds[@]}" >&2

rss() { # input → peak RSS in MB of deviation on it
  /usr/bin/time -v "$ts" deviation --piles "$piles" --profile "$profile" --scan "$1" --out dev.las --quiet \
    2> time.txt > /dev/null
  awk -F: '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' time.txt
}
rss_1m=$(rss random_1m.las)
rss_10m=$(rss random.las)

python3 - "$n" "$rss_1m" "$rss_10m" <<'PY'
import json, sys, platform, os, datetime
n, rss1, rss10 = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
t = {r["command"]: r["median"] for r in json.load(open("times.json"))["results"]}
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
print(f"# benches/compare.sh, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
      f"{os.cpu_count()} cores ({cpu}), {n} points, median of hyperfine runs\n")
print("| job | random order | sorted along the alignment |")
print("|---|---|---|")
for job in ["cat", "deviation", "deviation 1-thread", "durable copy", "translate", "translate --stream",
            "straighten", "tunnelstation", "tunnelstation --stream", "ferry", "ferry --stream"]:
    print(f"| {job} | {t[job + ' random']:.2f} s | {t[job + ' sorted']:.2f} s |")
print("\n| ratio (target) | random | sorted |")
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
row("deviation 2 threads / 1 thread (≤ 0.6)", lambda o: f"{t['deviation ' + o] / t['deviation 1-thread ' + o]:.2f}")
row("deviation, M points/s", lambda o: f"{n / t['deviation ' + o] / 1e6:.2f}")
print("\n| LAZ and registration | time | M points/s |")
print("|---|---|---|")
for job in ["cat laz", "deviation laz→las", "deviation las→laz", "deviation laz→laz",
            "transformation random", "tunnelregister random"]:
    print(f"| {job} | {t[job]:.2f} s | {n / max(t[job], 1e-9) / 1e6:.2f} |")
print("\n| scan format (same points) | time | M points/s | × the LAS read |")
print("|---|---|---|---|")
for job, name in [("deviation random", "LAS"), ("deviation e57", "E57 (target ≥ 0.5×)"), ("deviation pcd", "PCD binary"),
                  ("translate random", "pdal translate of the LAS")]:
    print(f"| {name} | {t[job]:.2f} s | {n / t[job] / 1e6:.2f} | {t['deviation random'] / t[job]:.2f} |")
print(f"\npeak RSS of deviation: {rss1:.0f} MB at 1 M points, {rss10:.0f} MB at {n / 1e6:.0f} M points "
      f"({100 * (rss10 - rss1) / rss1:+.0f} %; target within 10 %)")
PY
