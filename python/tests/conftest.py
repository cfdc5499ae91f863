"""Shared inputs of the binding tests: the tunnelscan CLI (the reference each
binding is checked against), a curved, graded piles file and a simulated scan
with its control pairs, made by the CLI itself."""

import json
import math
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cli():
    path = os.environ.get("TUNNELSCAN_BIN", str(ROOT / "target" / "debug" / "tunnelscan"))
    if not os.path.exists(path):
        pytest.fail(f"the tunnelscan CLI is not built at {path}: run `cargo build` first (or set TUNNELSCAN_BIN)")
    return path


def cli(*args):
    """Runs the CLI, returns its JSON."""
    out = subprocess.run([_cli(), *map(str, args)], capture_output=True, text=True)
    assert out.returncode == 0, f"tunnelscan {args}: {out.stderr}"
    return json.loads(out.stdout)


@pytest.fixture(scope="session")
def data(tmp_path_factory):
    d = tmp_path_factory.mktemp("tunnelscan")
    piles = d / "piles.csv"
    r = 500.0
    rows = ["station,x,y,z"]
    for i in range(7):
        s = 20.0 * i
        rows.append(f"{s},{600000 + r * math.sin(s / r)},{4000000 + r * (1 - math.cos(s / r))},{200 + 0.02 * s}")
    piles.write_text("\n".join(rows) + "\n")
    scan = d / "scan.las"
    cli("simulate", "--piles", piles, "--out", scan, "--pairs", d / "pairs0.csv", "--truth", d / "truth0.json",
        "--transform", "identity", "--setup-every", "40", "--step-deg", "1.5", "--max-range", "25",
        "--deform", "wall:40:80:-0.01", "--seed", "3")
    raw = d / "raw.las"
    cli("simulate", "--piles", piles, "--out", raw, "--pairs", d / "pairs.csv", "--truth", d / "truth.json",
        "--setup-every", "60", "--step-deg", "4", "--seed", "5")
    return {"dir": d, "piles": piles, "scan": scan, "pairs": d / "pairs.csv",
            "landxml": ROOT / "tests" / "data" / "alignment" / "landxml_road_cl_sample.xml",
            "ifc": ROOT / "tests" / "data" / "alignment" / "pass-alb012-correct_radius_parabolic_curve_type.ifc"}
