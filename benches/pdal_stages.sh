#!/usr/bin/env bash
# Times the tunnelscan PDAL stages against PDAL's own stages on the same
# 10 M-point LAS, one pipeline run each (whole `pdal pipeline` commands):
#   filters.tunnelstation  vs  filters.straighten      (per-point station pass)
#   filters.tunnelregister vs  filters.transformation  (apply a rigid transform)
# and prints points/s, total and net of a bare read (readers.las → writers.null).
#
# usage: benches/pdal_stages.sh BUILD_DIR [POINTS]
#   BUILD_DIR  the CMake build directory (holds pdal-plugins/)
#   POINTS     default 10000000
# Needs `pdal` on PATH (or PDAL=/path/to/pdal).
set -euo pipefail
build=$(cd "${1:?usage: $0 BUILD_DIR [POINTS]}" && pwd)
n=${2:-10000000}
pdal=${PDAL:-pdal}
export PDAL_DRIVER_PATH="$build/pdal-plugins"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# A 515 m centreline along +x with a gentle S-bend and a 1.5 % grade; points
# fill a 10 × 8 m box around it (a tunnel's bounding volume).
python3 - "$work" <<'PY'
import math, sys
w = sys.argv[1]
with open(f"{w}/piles.csv", "w") as f:
    f.write("station,x,y,z\n")
    for s in range(0, 516, 5):
        f.write(f"{s},{500000 + s},{4000000 + 3 * math.sin(s / 80)},{300 + 0.015 * s}\n")
with open(f"{w}/line.wkt", "w") as f:
    f.write("LINESTRING ZM (" + ", ".join(
        f"{500000 + s} {4000000 + 3 * math.sin(s / 80)} {300 + 0.015 * s} 0" for s in range(0, 516, 5)) + ")")
with open(f"{w}/profile.toml", "w") as f:
    f.write('kind = "straight-wall-arch"\n')
PY
cat > "$work/make.json" <<JSON
[{"type": "readers.faux", "mode": "random", "count": $n,
  "bounds": "([500001,500514],[3999995,4000005],[298,311])"},
 {"type": "writers.las", "filename": "$work/scan.las", "scale_x": 0.001, "scale_y": 0.001, "scale_z": 0.001,
  "offset_x": "auto", "offset_y": "auto", "offset_z": "auto"}]
JSON
"$pdal" pipeline "$work/make.json"
polyline=$(cat "$work/line.wkt")
pairs="id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z;a,500000,4000000,300,500010,4000002,301;b,500500,4000000,300,500510,4000002,301;c,500250,4000005,306,500260,4000007,307;d,500100,3999995,302,500110,3999997,303"

time_pipeline() { # name, json-stage (or empty), mode
  local name=$1 stage=$2 mode=$3 json="$work/p.json" t0 t1
  if [ -n "$stage" ]; then
    echo "[\"$work/scan.las\", $stage, {\"type\": \"writers.null\"}]" > "$json"
  else
    echo "[\"$work/scan.las\", {\"type\": \"writers.null\"}]" > "$json"
  fi
  t0=$(date +%s.%N)
  "$pdal" pipeline "$json" "--$mode"
  t1=$(date +%s.%N)
  python3 -c "import sys; t=float(sys.argv[2])-float(sys.argv[1]); r=float(sys.argv[4]); n=int(sys.argv[3]);
net = t - r if r > 0 else t
print(f'%-34s %-8s %7.2f s  %6.2f M points/s  (net of read: %6.2f M/s)' % (sys.argv[5], sys.argv[6], t, n/t/1e6, n/max(net,1e-9)/1e6))" \
    "$t0" "$t1" "$n" "${read_time:-0}" "$name" "$mode"
  last=$(python3 -c "import sys; print(float(sys.argv[2])-float(sys.argv[1]))" "$t0" "$t1")
}

echo "points: $n"
read_time=0
time_pipeline "readers.las → writers.null" "" nostream; read_time=$last
for mode in stream nostream; do
  time_pipeline "filters.straighten" "{\"type\": \"filters.straighten\", \"polyline\": \"$polyline\"}" $mode
  time_pipeline "filters.tunnelstation" "{\"type\": \"filters.tunnelstation\", \"piles\": \"$work/piles.csv\"}" $mode
  time_pipeline "filters.tunnelstation (+Deviation)" "{\"type\": \"filters.tunnelstation\", \"piles\": \"$work/piles.csv\", \"profile\": \"$work/profile.toml\"}" $mode
  time_pipeline "filters.transformation" "{\"type\": \"filters.transformation\", \"matrix\": \"1 0 0 10 0 1 0 2 0 0 1 1 0 0 0 1\"}" $mode
  time_pipeline "filters.tunnelregister" "{\"type\": \"filters.tunnelregister\", \"pairs\": \"$pairs\"}" $mode
done
