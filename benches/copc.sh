#!/usr/bin/env bash
# COPC sections against the full LAS pass (issue 15): simulates a 2 km
# georeferenced tunnel scan of about 10 M points (LAS), converts it with PDAL's
# writers.copc keeping the LAS's scale and offset, then
#   1. checks that ten sections cut from the COPC file hold exactly the points
#      (and statistics to 1e-9) of the LAS full pass, and prints how many of
#      the COPC file's points were decoded (tests/copc.rs,
#      ten_sections_of_the_bench_files), for three slab shapes;
#   2. times `tunnelscan section` with the same ten stations on the LAS
#      (raw path), a LAZ of it (full pass, parallel decompression) and the
#      COPC file (hyperfine, 3 runs).
# Usage: benches/copc.sh [TUNNELSCAN] [STEP_DEG]   (STEP_DEG 0.75 gives ~10 M points)
# Needs: a release build (cargo build --release), PDAL (pdal on PATH or
# /opt/pdal/bin/pdal), hyperfine, about 1 GB in $TMPDIR.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-target/release/tunnelscan}
STEP=${2:-0.75}
PDAL=${PDAL:-$(command -v pdal || echo /opt/pdal/bin/pdal)}
command -v hyperfine >/dev/null || { echo "copc.sh: needs hyperfine (apt-get install hyperfine)" >&2; exit 1; }
"$PDAL" --version >/dev/null || { echo "copc.sh: needs PDAL (set PDAL=/path/to/pdal)" >&2; exit 1; }
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
# The tests' centreline (tests/copc.rs, write_piles), 2 km long.
python3 - "$WORK/piles.csv" <<'PY'
import math, sys
h, r, length = math.radians(30), 600.0, 2000.0
straight = length / 2
rows = ["station,x,y,z"]
for k in range(int(length / 20) + 1):
    s = 20.0 * k
    if s <= straight:
        x, y = s * math.cos(h), s * math.sin(h)
    else:
        th = h + (s - straight) / r
        x = straight * math.cos(h) + r * (math.sin(th) - math.sin(h))
        y = straight * math.sin(h) - r * (math.cos(th) - math.cos(h))
    rows.append(f"{s},{512000 + x:.6f},{4100000 + y:.6f},{300 + 0.01 * s:.6f}")
open(sys.argv[1], "w").write("\n".join(rows) + "\n")
PY
"$BIN" simulate --piles "$WORK/piles.csv" --out "$WORK/scan.las" --pairs "$WORK/pairs.csv" --truth "$WORK/truth.json" \
    --step-deg "$STEP" --transform identity > "$WORK/sim.json"
read -r sx sy sz ox oy oz < <(python3 - "$WORK/scan.las" <<'PY'
import struct, sys
d = open(sys.argv[1], "rb").read(227)
print(*struct.unpack_from("<3d", d, 131), *struct.unpack_from("<3d", d, 155))
PY
)
"$PDAL" translate "$WORK/scan.las" "$WORK/scan.copc.laz" --writer writers.copc \
    --writers.copc.scale_x="$sx" --writers.copc.scale_y="$sy" --writers.copc.scale_z="$sz" \
    --writers.copc.offset_x="$ox" --writers.copc.offset_y="$oy" --writers.copc.offset_z="$oz"
"$PDAL" translate "$WORK/scan.las" "$WORK/scan.laz" --writer writers.las --writers.las.compression=true --writers.las.forward=all
echo "scan: $(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["points"])' "$WORK/sim.json") points;" \
    "LAS $(du -m "$WORK/scan.las" | cut -f1) MB, COPC $(du -m "$WORK/scan.copc.laz" | cut -f1) MB"
echo
echo "| thickness (m) | extent (m) | COPC points | decoded | share | nodes read |"
echo "|---|---|---|---|---|---|"
TUNNELSCAN_COPC_BENCH="$WORK" cargo test --release --quiet --test copc -- --ignored --nocapture ten_sections_of_the_bench_files 2>/dev/null | grep '^|'
# The ten stations of the test: 5 %, 15 %, ... 95 % of the length, + 0.37 m.
AT=$(python3 -c 'print(",".join(f"{2000 * (0.05 + 0.1 * k) + 0.37:.2f}" for k in range(10)))')
echo
hyperfine --runs 3 --warmup 1 --export-markdown "$WORK/h.md" \
    -n "section LAS (full pass)" "$BIN section --piles $WORK/piles.csv --scan $WORK/scan.las --at $AT --out $WORK/las --quiet" \
    -n "section LAZ (full pass)" "$BIN section --piles $WORK/piles.csv --scan $WORK/scan.laz --at $AT --out $WORK/laz --quiet" \
    -n "section COPC (nodes)" "$BIN section --piles $WORK/piles.csv --scan $WORK/scan.copc.laz --at $AT --out $WORK/copc --quiet" > /dev/null
cat "$WORK/h.md"
