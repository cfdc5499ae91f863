#!/usr/bin/env bash
# `tunnelscan rings` (one pass collecting each ring's points, then the robust
# ellipse fit of every ring and the joint steps) against a bare `tunnelscan
# deviation` pass over the same shield scan: the fit must not cost more than
# the pass that feeds it. Writes a synthetic scan of a straight shield tunnel
# (circle R = 2.75 m, rings of 1.2 m, POINTS_PER_RING points per ring, each
# ring offset and ovalised by a few millimetres, 0.5 mm noise, the track bed
# below v = -2.0 left bare) for each ring count in RINGS, then times RUNS
# rounds, each round one of each, alternating so that a host whose speed
# drifts slows both alike:
#   deviation --scan scan.las        (one read, one write of the deviations)
#   rings --scan scan.las            (one read, collect, fit, joints, two CSVs)
# and prints medians of wall time and CPU time (user + system, steadier on a
# shared host), points per second of each and the ratios.
# Usage: benches/rings.sh [TUNNELSCAN] [RINGS...]   (RUNS=5, POINTS_PER_RING=20000 by default)
# Needs: python3 with numpy and laspy, a release build (cargo build --release).
set -euo pipefail
BIN=${1:-target/release/tunnelscan}
shift || true
RINGS=${*:-150}
RUNS=${RUNS:-5}
PER_RING=${POINTS_PER_RING:-20000}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
printf '| rings × points | points | deviation wall / CPU (s) | rings wall / CPU (s) | deviation M points/s (wall / CPU) | rings M points/s (wall / CPU) | wall ratio | CPU ratio |\n|---|---|---|---|---|---|---|---|\n'
for n in $RINGS; do
    d="$WORK/rings-$n"
    mkdir -p "$d"
    python3 - "$BIN" "$d" "$n" "$PER_RING" "$RUNS" <<'PY'
import os, statistics, subprocess, sys, time
import laspy, numpy as np
bin, d, n, per, runs = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
width, first, radius, invert = 1.2, 1.0, 2.75, -2.0
length = first + n * width + 1.0
with open(f"{d}/axis.csv", "w") as f:
    f.write(f"station,x,y,z\n0,0,0,0\n{length / 2},{length / 2},0,0\n{length},{length},0,0\n")
with open(f"{d}/circle.toml", "w") as f:
    f.write(f'kind = "circle"\nradius = {radius}\nlining_thickness = 0.3\ninvert = {invert}\n')
# Along +x: u = y, v = z. Ring k: centre offset (du, dv), semi-axes radius ± e
# along an axis at angle phi; points uniform in station over the ring and in
# angle over the lining above the bed (|crown angle| < 135°).
rng = np.random.default_rng(7)
ring = np.repeat(np.arange(n), per)
x = first + (ring + rng.random(n * per)) * width
t = np.radians(rng.uniform(-135.0, 135.0, n * per))
du, dv = rng.normal(0, 0.005, n)[ring], rng.normal(0, 0.005, n)[ring]
e, phi = rng.uniform(0, 0.01, n)[ring], rng.uniform(0, np.pi, n)[ring]
r = radius + e * np.cos(2 * (t - phi)) + rng.normal(0, 0.0005, n * per)
h = laspy.LasHeader(point_format=1, version="1.2")
h.scales = np.array([0.0001] * 3)
h.offsets = np.array([0.0, 0.0, 0.0])
las = laspy.LasData(h)
las.x, las.y, las.z = x, du + r * np.sin(t), dv + r * np.cos(t)
las.write(f"{d}/scan.las")
points = n * per
common = ["--alignment", f"{d}/axis.csv", "--profile", f"{d}/circle.toml", "--scan", f"{d}/scan.las", "--quiet"]
deviation = [bin, "deviation", *common, "--out", f"{d}/dev.las"]
rings = [bin, "rings", *common, "--ring-width", str(width), "--first-station", str(first),
         "--joints-deg", "0,60,120,180,240,300", "--out", f"{d}/rings"]

def timed(cmd):
    before = os.times()
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if p.returncode != 0:
        sys.exit(f"rings.sh: {' '.join(cmd)} failed: {p.stderr.decode(errors='replace')}")
    wall = time.perf_counter() - t0
    after = os.times()
    return wall, (after.children_user - before.children_user) + (after.children_system - before.children_system)

timed(deviation), timed(rings)  # warm-up
rows = {"deviation": [], "rings": []}
for _ in range(runs):
    rows["deviation"].append(timed(deviation))
    rows["rings"].append(timed(rings))
med = lambda xs: statistics.median(xs)
dw, dc = med([r[0] for r in rows["deviation"]]), med([r[1] for r in rows["deviation"]])
rw, rc = med([r[0] for r in rows["rings"]]), med([r[1] for r in rows["rings"]])
m = points / 1e6
print(f"| {n} × {per:,} | {points:,} | {dw:.2f} / {dc:.2f} | {rw:.2f} / {rc:.2f} | {m / dw:.2f} / {m / dc:.2f} | {m / rw:.2f} / {m / rc:.2f} | {rw / dw:.2f} | {rc / dc:.2f} |")
PY
done
