"""Bad input through the tunnelscan PDAL stages (issue 14), one table row per
case, each run by the real `pdal` application in standard and stream mode:
bad option values, missing and garbage files, wrong or clashing dimensions,
NaN and empty inputs. A row that must fail must end in a PDAL error (exit
code 1) whose message names the offending option, file or value, and never
in a crash of the host process (a signal, an abort, a Rust panic, an uncaught
C++ exception); a row that must pass (NaN points, an empty cloud) must exit 0.

Environment: PDAL (the pdal application), PDAL_DRIVER_PATH (the directory of
the built stages).
"""

import json
import os
import subprocess
import tempfile
import unittest
from pathlib import Path

PDAL = os.environ.get("PDAL", "pdal")
CRASH_WORDS = ["panicked", "Segmentation fault", "terminate called", "Aborted", "AddressSanitizer", "core dumped"]

PILES = "station,x,y,z\n0,0,0,0\n50,50,0,0\n100,100,0,0\n"
PROFILE = 'kind = "straight-wall-arch"\nwall_height = 1.56\narch_radius = 4.2\nroad_width = 7.0\nlining_thickness = 0.2\n'
PAIRS = "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,-4,1,10,-9,3\nB,30,4,1,40,-1,3\nC,60,0,5.5,70,-5,7.5\nD,90,-4,1,100,-9,3\n"
FILES = {
    "piles.csv": PILES,
    "profile.toml": PROFILE,
    "pairs.csv": PAIRS,
    "garbage.csv": "\x7fELF\x01\x02\x00\x03 not a table at all",
    "empty.csv": "",
    "one_pile.csv": "station,x,y,z\n0,0,0,0\n",
    "nan_pile.csv": "station,x,y,z\n0,0,0,0\n50,nan,0,0\n100,100,0,0\n",
    "span.csv": "station,x,y,z\n0,0,0,0\n1e12,100,0,0\n",
    "bad_profile.toml": "kind = [[[\n",
    "huge_profile.toml": 'kind = "straight-wall-arch"\narch_radius = 1e300\n',
    "collinear_pairs.csv": "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,1,0,0,1,0,0\nC,2,0,0,2,0,0\n",
    "short_pairs.csv": "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,1,0,0,1,0,0\n",
    "nan_points.txt": "X,Y,Z\n10,0,1\nnan,0,1\n20,inf,2\n30,1,-inf\n",
    "no_xyz.txt": "A,B\n1,2\n3,4\n",
    "station_u8.txt": "X,Y,Z,Station\n10,0,1,7\n20,1,2,9\n",
    "sectionindex.txt": "X,Y,Z,SectionIndex\n10,0,1,-7.5\n20,1,2,9.25\n",
}

LONG_PATH = "/".join(["d" * 250] * 5) + "/missing.csv"


def faux(count=5):
    return {"type": "readers.faux", "mode": "ramp", "count": count, "bounds": "([1,99],[-3,3],[0,5])"}


def text(name):
    return {"type": "readers.text", "filename": name}


def station(**options):
    return {"type": "filters.tunnelstation", **options}


def section(**options):
    return {"type": "filters.tunnelsection", **options}


def register(**options):
    return {"type": "filters.tunnelregister", **options}


# (name, reader, stage, expected): expected is the word the error must name,
# or None when the pipeline must succeed. File names are relative to the
# scratch directory ("@name" is replaced by its path).
CASES = [
    # filters.tunnelstation
    ("station without a centreline", faux(), station(), "piles"),
    ("station with piles and alignment", faux(), station(piles="@piles.csv", alignment="@piles.csv"), "alignment"),
    ("station piles missing", faux(), station(piles="@missing.csv"), "missing.csv"),
    ("station piles a directory", faux(), station(piles="@"), "piles"),
    ("station piles garbage", faux(), station(piles="@garbage.csv"), "garbage.csv"),
    ("station piles empty", faux(), station(piles="@empty.csv"), "empty.csv"),
    ("station one pile", faux(), station(piles="@one_pile.csv"), "one_pile.csv"),
    ("station NaN pile", faux(), station(piles="@nan_pile.csv"), "nan_pile.csv"),
    ("station 1e12 m of station", faux(), station(piles="@span.csv"), "span.csv"),
    # The library's message is read in full (no fixed buffer): a 1300-character
    # path is named to its end.
    ("station piles path of 1300 characters", faux(), station(piles="@" + LONG_PATH), LONG_PATH),
    ("station alignment name absent", faux(), station(alignment="@piles.csv", alignment_name="Nope"), "Nope"),
    ("station profile missing", faux(), station(piles="@piles.csv", profile="@missing.toml"), "missing.toml"),
    ("station profile garbage", faux(), station(piles="@piles.csv", profile="@bad_profile.toml"), "bad_profile.toml"),
    ("station profile arch 1e300", faux(), station(piles="@piles.csv", profile="@huge_profile.toml"), "arch_radius"),
    ("station plane sideways", faux(), station(piles="@piles.csv", plane="sideways"), "plane"),
    ("station plane empty", faux(), station(piles="@piles.csv", plane=""), "plane"),
    ("station max_distance NaN", faux(), station(piles="@piles.csv", max_distance="nan"), "max_distance"),
    ("station max_distance inf", faux(), station(piles="@piles.csv", max_distance="inf"), "max_distance"),
    ("station max_distance negative", faux(), station(piles="@piles.csv", max_distance=-1), "max_distance"),
    # 0 is no longer "no limit": the library refuses it (no limit = not given).
    ("station max_distance 0", faux(), station(piles="@piles.csv", max_distance=0), "max_distance = 0: must be > 0"),
    ("station max_distance not a number", faux(), station(piles="@piles.csv", max_distance="far"), "max_distance"),
    ("station NaN and infinite points", text("@nan_points.txt"), station(piles="@piles.csv", profile="@profile.toml"), None),
    ("station empty cloud", faux(0), station(piles="@piles.csv", profile="@profile.toml"), None),
    ("station without X/Y/Z", text("@no_xyz.txt"), station(piles="@piles.csv"), None),
    ("station over an existing Station", text("@station_u8.txt"), station(piles="@piles.csv"), None),
    # filters.tunnelsection
    ("section without stations", faux(), section(piles="@piles.csv"), "every"),
    ("section stations and every", faux(), section(piles="@piles.csv", stations=[10], every=5), None),
    ("section stations, every, from and to", faux(), section(piles="@piles.csv", stations=[10], every=5, **{"from": 20, "to": 40}), None),
    ("section stations outside", faux(), section(piles="@piles.csv", stations=[500]), "500"),
    ("section station NaN", faux(), section(piles="@piles.csv", stations=["nan"]), "stations"),
    ("section stations not numbers", faux(), section(piles="@piles.csv", stations=["ten"]), "stations"),
    ("section every 1e-9", faux(), section(piles="@piles.csv", every=1e-9), "every"),
    ("section every negative", faux(), section(piles="@piles.csv", every=-5), "every"),
    ("section every NaN", faux(), section(piles="@piles.csv", every="nan"), "every"),
    ("section from after to", faux(), section(piles="@piles.csv", every=5, **{"from": 80, "to": 20}), "from"),
    ("section from with stations", faux(), section(piles="@piles.csv", stations=[10], **{"from": 5}), "from"),
    ("section thickness 0", faux(), section(piles="@piles.csv", stations=[10], thickness=0), "thickness"),
    ("section thickness inf", faux(), section(piles="@piles.csv", stations=[10], thickness="inf"), "thickness"),
    ("section extent NaN", faux(), section(piles="@piles.csv", stations=[10], extent="nan"), "extent"),
    ("section plane sideways", faux(), section(piles="@piles.csv", stations=[10], plane="sideways"), "plane"),
    ("section piles missing", faux(), section(piles="@missing.csv", stations=[10]), "missing.csv"),
    ("section piles garbage", faux(), section(piles="@garbage.csv", stations=[10]), "garbage.csv"),
    ("section NaN and infinite points", text("@nan_points.txt"), section(piles="@piles.csv", stations=[10, 20]), None),
    ("section empty cloud", faux(0), section(piles="@piles.csv", every=10), None),
    ("section over an existing SectionIndex", text("@sectionindex.txt"), section(piles="@piles.csv", stations=[10, 20]), None),
    # filters.tunnelregister
    ("register without pairs", faux(), register(), "pairs"),
    ("register pairs missing", faux(), register(pairs="@missing.csv"), "missing.csv"),
    ("register pairs a directory", faux(), register(pairs="@"), "pairs"),
    ("register pairs garbage", faux(), register(pairs="@garbage.csv"), "garbage.csv"),
    ("register pairs empty file", faux(), register(pairs="@empty.csv"), "empty.csv"),
    ("register two pairs", faux(), register(pairs="@short_pairs.csv"), "pairs"),
    ("register collinear pairs", faux(), register(pairs="@collinear_pairs.csv"), "collinear"),
    ("register pairs and pairs_text", faux(), register(pairs="@pairs.csv", pairs_text=PAIRS), "pairs_text"),
    ("register inline CSV in pairs", faux(), register(pairs=PAIRS.replace("\n", ";")), "pairs"),
    ("register inline with NaN", faux(), register(pairs_text="id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z;A,0,0,0,nan,0,0;B,1,0,0,1,0,0;C,0,1,0,0,1,0"), "<inline>"),
    ("register inline header only", faux(), register(pairs_text="id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z"), "pairs"),
    ("register robust not a bool", faux(), register(pairs="@pairs.csv", robust="maybe"), "robust"),
    ("register pairs_text with newlines", faux(), register(pairs_text=PAIRS), None),
    ("register NaN and infinite points", text("@nan_points.txt"), register(pairs="@pairs.csv"), None),
    ("register empty cloud", faux(0), register(pairs="@pairs.csv"), None),
]


def resolve(value, tmp):
    if isinstance(value, str) and value.startswith("@"):
        return str(Path(tmp) / value[1:])
    if isinstance(value, list):
        return [resolve(v, tmp) for v in value]
    if isinstance(value, dict):
        return {k: resolve(v, tmp) for k, v in value.items()}
    return value


class BadInput(unittest.TestCase):
    def test_every_row_errors_cleanly_or_passes(self):
        failures = []
        with tempfile.TemporaryDirectory() as tmp:
            for name, body in FILES.items():
                (Path(tmp) / name).write_text(body)
            out = str(Path(tmp) / "out.txt")
            for i, (name, reader, stage, expected) in enumerate(CASES):
                pipe = [resolve(reader, tmp), resolve(stage, tmp), {"type": "writers.text", "filename": out}]
                path = Path(tmp) / f"case{i}.json"
                path.write_text(json.dumps(pipe))
                for mode in ["--nostream", "--stream"]:
                    p = subprocess.run([PDAL, "pipeline", str(path), mode], capture_output=True, text=True)
                    err = p.stderr
                    label = f"{name} ({mode})"
                    crashed = p.returncode < 0 or p.returncode > 1 or any(w in err for w in CRASH_WORDS)
                    if crashed:
                        failures.append(f"{label}: crashed, exit {p.returncode}: {err.strip()}")
                    elif expected is None and p.returncode != 0:
                        failures.append(f"{label}: failed, should pass: {err.strip()}")
                    elif expected is not None and p.returncode == 0:
                        failures.append(f"{label}: passed, should fail naming '{expected}'")
                    elif expected is not None and expected not in err:
                        failures.append(f"{label}: the message does not name '{expected}': {err.strip()}")
                    else:
                        print(f"ok {label}: exit {p.returncode} {err.strip()[:160]}")
        self.assertEqual(failures, [], "\n" + "\n".join(failures))


if __name__ == "__main__":
    unittest.main(verbosity=2)
