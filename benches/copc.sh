#!/usr/bin/env bash
# COPC sections against the full LAS pass (issue 15): simulates georeferenced
# tunnel scans (LAS) of LENGTHS metres at the same density (2 km: about 10 M
# points), converts each to COPC with PDAL's writers.copc (nodes of up to
# about 10⁵ points) and with the copc-rs crate (nodes of at most 2 048
# points, written by the test), both keeping the LAS's scale and offset, then
#   1. checks that ten sections cut from each COPC file hold exactly the
#      points (and statistics to 1e-9) of the LAS full pass, and prints how
#      many of the file's points were decoded and how many nodes were read
#      against those whose cube meets a slab's oriented box and those
#      holding a point of a slab (tests/copc.rs,
#      ten_sections_of_the_bench_files), for three slab shapes: the decoded
#      count stays flat as the tunnel doubles;
#   2. times `tunnelscan section` with the same ten stations on the first
#      tunnel's LAS (raw path), a LAZ of it (full pass, parallel
#      decompression) and both COPC files (hyperfine, 3 runs).
# Usage: benches/copc.sh [TUNNELSCAN] [STEP_DEG] [LENGTHS]
#   (STEP_DEG 0.75 gives ~10 M points per 2 km; LENGTHS default "2000 4000")
# Needs: a release build (cargo build --release), hyperfine, about 2 GB in
# $TMPDIR; PDAL (pdal on PATH or /opt/pdal/bin/pdal) for the PDAL rows
# (skipped with a note without it).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-target/release/tunnelscan}
STEP=${2:-0.75}
LENGTHS=${3:-2000 4000}
PDAL=${PDAL:-$(command -v pdal || echo /opt/pdal/bin/pdal)}
command -v hyperfine >/dev/null || { echo "copc.sh: needs hyperfine (apt-get install hyperfine)" >&2; exit 1; }
HAVE_PDAL=1
"$PDAL" --version >/dev/null 2>&1 || { HAVE_PDAL=0; echo "copc.sh: no PDAL (set PDAL=/path/to/pdal): the PDAL rows are skipped" >&2; }
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
DIRS=()
for L in $LENGTHS; do
    D="$WORK/$L"
    mkdir -p "$D"
    DIRS+=("$D")
    # The tests' centreline (tests/copc.rs, write_piles), L metres long.
    python3 - "$D/piles.csv" "$L" <<'PY'
import math, sys
h, r, length = math.radians(30), 600.0, float(sys.argv[2])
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
    rows.append(f"{s:g},{512000 + x:.6f},{4100000 + y:.6f},{300 + 0.01 * s:.6f}")
open(sys.argv[1], "w").write("\n".join(rows) + "\n")
PY
    "$BIN" simulate --piles "$D/piles.csv" --out "$D/scan.las" --pairs "$D/pairs.csv" --truth "$D/truth.json" \
        --step-deg "$STEP" --transform identity > "$D/sim.json"
    if [ "$HAVE_PDAL" = 1 ]; then
        read -r sx sy sz ox oy oz < <(python3 - "$D/scan.las" <<'PY'
import struct, sys
d = open(sys.argv[1], "rb").read(227)
print(*struct.unpack_from("<3d", d, 131), *struct.unpack_from("<3d", d, 155))
PY
)
        "$PDAL" translate "$D/scan.las" "$D/scan.copc.laz" --writer writers.copc \
            --writers.copc.scale_x="$sx" --writers.copc.scale_y="$sy" --writers.copc.scale_z="$sz" \
            --writers.copc.offset_x="$ox" --writers.copc.offset_y="$oy" --writers.copc.offset_z="$oz"
    fi
    echo "$L m: $(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["points"])' "$D/sim.json") points," \
        "LAS $(du -m "$D/scan.las" | cut -f1) MB"
done
D0=${DIRS[0]}
[ "$HAVE_PDAL" = 1 ] && "$PDAL" translate "$D0/scan.las" "$D0/scan.laz" --writer writers.las --writers.las.compression=true --writers.las.forward=all
echo
echo "| tunnel (m) | COPC writer | thickness (m) | extent (m) | COPC points | decoded | share | nodes read / in file | nodes meeting a slab's oriented box | nodes holding a slab point |"
echo "|---|---|---|---|---|---|---|---|---|---|"
TUNNELSCAN_COPC_BENCH=$(IFS=:; echo "${DIRS[*]}") \
    cargo test --release --quiet --test copc -- --ignored --nocapture ten_sections_of_the_bench_files 2>/dev/null | grep '^|'
for D in "${DIRS[@]}"; do
    echo "$(basename "$D") m: COPC sizes: $(cd "$D" && du -m ./*.copc.laz | tr '\t\n' '  ')"
done
# The ten stations of the test: 5 %, 15 %, ... 95 % of the first length, + 0.37 m.
L0=$(basename "$D0")
AT=$(python3 -c 'import sys; l = float(sys.argv[1]); print(",".join(f"{l * (0.05 + 0.1 * k) + 0.37:.2f}" for k in range(10)))' "$L0")
echo
RUNS=(-n "section LAS (full pass)" "$BIN section --piles $D0/piles.csv --scan $D0/scan.las --at $AT --out $WORK/las --quiet")
if [ "$HAVE_PDAL" = 1 ]; then
    RUNS+=(-n "section LAZ (full pass)" "$BIN section --piles $D0/piles.csv --scan $D0/scan.laz --at $AT --out $WORK/laz --quiet")
    RUNS+=(-n "section COPC, PDAL (nodes)" "$BIN section --piles $D0/piles.csv --scan $D0/scan.copc.laz --at $AT --out $WORK/copc --quiet")
fi
RUNS+=(-n "section COPC, copc-rs (nodes)" "$BIN section --piles $D0/piles.csv --scan $D0/scan-rs.copc.laz --at $AT --out $WORK/copc-rs --quiet")
hyperfine --runs 3 --warmup 1 --export-markdown "$WORK/h.md" "${RUNS[@]}" > /dev/null
cat "$WORK/h.md"
