#!/bin/sh
# Bounded byte-mutation fuzzing of every parser and two C ABI entry points
# (tests/hostile_fuzz.rs). Usage: fuzz/run.sh [SECONDS_PER_TARGET] (default 60).
# Each target runs in its own process, so an abort or hang (killed after
# SECONDS + 120 s) is reported as a crash of that target alone.
set -u
cd "$(dirname "$0")/.."
secs=${1:-60}
export TUNNELSCAN_FUZZ_SECONDS="$secs"
cargo test --locked --test hostile_fuzz --no-run >/dev/null 2>&1 || { echo "fuzz: build failed"; exit 1; }
crashes=0
for t in fuzz_piles_csv fuzz_pairs_csv fuzz_profile_toml_and_polyline fuzz_ply_and_obj fuzz_las_header fuzz_landxml_and_ifc fuzz_gauge_csv fuzz_c_abi fuzz_point_text fuzz_point_ply fuzz_point_pcd fuzz_point_e57; do
    out=$(timeout $((secs + 120)) cargo test --locked -q --test hostile_fuzz "$t" -- --ignored --exact --nocapture 2>&1)
    rc=$?
    line=$(printf '%s\n' "$out" | grep -E '^fuzz target|crash after' | head -1)
    if [ $rc -ne 0 ]; then
        crashes=$((crashes + 1))
        echo "CRASH $t (exit $rc): ${line:-$(printf '%s\n' "$out" | tail -3)}"
    else
        echo "$line"
    fi
done
echo "fuzz: 12 targets, $secs s each, $crashes crashing"
[ $crashes -eq 0 ]
