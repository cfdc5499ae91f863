#!/usr/bin/env bash
# `tunnelscan run` against a bare `tunnelscan deviation` pass over the same
# scan: the workflow reads the scan once (plus a strided ICP sample), so its
# time should stay within 1.3x the bare pass. Generates the demo project at
# two scan densities (STEPS, degrees: 1.5 gives ~1 M points, 0.5 ~10 M), turns
# ICP off (the ratio is about the pass; ICP time is reported by `run` itself),
# drops the second epoch (its scan is a second pass), writes the registered
# scan once, then times with hyperfine (3 runs each):
#   deviation --scan registered.las        (one read, one write)
#   run tunnel.toml                        (sweep, pairs, one pass with 27 sections,
#                                           gauge, unrolled map, report)
# Usage: benches/one_pass.sh [TUNNELSCAN] [STEPS...]
# Needs: hyperfine, a release build (cargo build --release).
set -euo pipefail
BIN=${1:-target/release/tunnelscan}
shift || true
STEPS=${*:-1.5 0.5}
command -v hyperfine >/dev/null || { echo "one_pass.sh: needs hyperfine (apt-get install hyperfine)" >&2; exit 1; }
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
printf '| scan step | points | deviation (s) | run (s) | run / deviation |\n|---|---|---|---|---|\n'
for step in $STEPS; do
    d="$WORK/demo-$step"
    "$BIN" demo --out "$d" --step-deg "$step" --quiet > /dev/null
    sed -i 's/^icp *= *true/icp = false/' "$d/input/tunnel.toml"
    # One epoch: the ratio is about one scan's pass (the demo's second epoch
    # is a second scan, a second pass); the gauge and the map stay.
    sed -i '/^\[\[epochs\]\]/,/^\[monitoring\]/{/^\[monitoring\]/!d}' "$d/input/tunnel.toml"
    "$BIN" run "$d/input/tunnel.toml" --out "$d/once" --registered --quiet > "$d/once.json"
    points=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['points'])" "$d/once.json")
    piles="$d/input/piles.csv --profile $d/input/profile.toml"
    hyperfine --runs 3 --warmup 1 --export-json "$d/h.json" \
        -n deviation "$BIN deviation --piles $piles --scan $d/once/registered.las --out $d/dev.las --quiet" \
        -n run "$BIN run $d/input/tunnel.toml --out $d/run --quiet" > /dev/null
    python3 - "$d/h.json" "$step" "$points" <<'EOF'
import json, sys, statistics
r = {x["command"]: statistics.median(x["times"]) for x in json.load(open(sys.argv[1]))["results"]}
print(f"| {sys.argv[2]}° | {int(sys.argv[3]):,} | {r['deviation']:.2f} | {r['run']:.2f} | {r['run'] / r['deviation']:.2f} |")
EOF
done
