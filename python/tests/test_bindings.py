"""Every binding against the tunnelscan CLI on the same inputs, its results
as Python objects, and a bad input per binding (the exception of the
library's kind of error with the library's message, no crash)."""

import csv
import pickle

import laspy
import numpy as np
import pytest

import tunnelscan
from tunnelscan import (Alignment, DegenerateError, InvalidParameterError, IoError, LasError, NoConvergenceError,
                        OutsideAlignmentError, ParseError, Profile, StationOutOfRangeError, TunnelscanError)

from conftest import cli


def piles_array(path):
    with open(path) as f:
        return np.array([[float(r[k]) for k in ("station", "x", "y", "z")] for r in csv.DictReader(f)])


def sample_points(scan, every=97):
    las = laspy.read(scan)
    return np.ascontiguousarray(np.column_stack([las.x, las.y, las.z])[::every])


@pytest.mark.parametrize("kind", ["piles", "landxml", "ifc"])
def test_alignment_frame_and_locate_match_the_cli(data, kind):
    path = data[kind]
    a = Alignment.from_file(path)
    s = a.start + 0.37 * (a.end - a.start)
    f = a.frame(s)
    ref = cli("frame", "--alignment", path, "--at", s)
    for row, key in zip(f, ["point", "tangent", "lateral_axis", "up_axis", "normal"]):
        assert row.tolist() == ref[key]
    p = f[0] + 2.0 * f[2] + 3.0 * f[3]
    loc = a.locate(p[None, :])
    ref = cli("locate", "--alignment", path, "--point", ",".join(repr(float(c)) for c in p))
    assert loc[0].tolist() == [ref["station"], ref["lateral"], ref["vertical"], ref["distance"]]


def test_alignment_from_piles_is_the_file_alignment(data):
    a, b = Alignment.from_piles(piles_array(data["piles"])), Alignment.from_file(data["piles"])
    assert (a.start, a.end) == (b.start, b.end)
    assert np.array_equal(a.frame(33.3), b.frame(33.3))
    # A Fortran-ordered (non-contiguous) array is read correctly too.
    assert np.array_equal(Alignment.from_piles(np.asfortranarray(piles_array(data["piles"]))).frame(50.0), b.frame(50.0))


def test_profile_areas_match_the_cli(data, tmp_path):
    ref = cli("profile", "--at", 0, "--svg", tmp_path / "p.svg")
    assert Profile.arch().areas(0.0) == (ref["intrados_area"], ref["extrados_area"], ref["lining_area"])


def test_sweep_matches_the_cli_model(data, tmp_path):
    v, t = tunnelscan.sweep(Alignment.from_file(data["piles"]), Profile.arch(), unit_length=5.0)
    ref = cli("model", "--piles", data["piles"], "--unit-length", 5, "--out", tmp_path / "m.ply")
    assert (len(v), len(t)) == (ref["vertices"], ref["triangles"])
    assert t.dtype == np.uint32 and v.flags["C_CONTIGUOUS"]
    # The divergence theorem over the triangles, computed here.
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    c0 = v.mean(axis=0)
    volume = np.einsum("ij,ij->i", a - c0, np.cross(b - c0, c - c0)).sum() / 6.0
    assert volume == pytest.approx(ref["volume"], rel=1e-9)


def test_register_matches_the_cli(data):
    with open(data["pairs"]) as f:
        rows = list(csv.DictReader(f))
    scan = np.array([[float(r[f"scan_{k}"]) for k in "xyz"] for r in rows])
    bim = np.array([[float(r[f"bim_{k}"]) for k in "xyz"] for r in rows])
    w = np.array([float(r["weight"]) for r in rows])
    m, report = tunnelscan.register(scan, bim, w)
    ref = cli("register", "--pairs", data["pairs"])
    assert m.shape == (4, 4) and m.ravel().tolist() == ref["matrix"]
    # One report builder: the CLI's keys, in its order, and its values; only
    # the pairs' ids differ (the bindings number the rows).
    assert list(report) == list(ref)
    ids = {r["id"]: str(k) for k, r in enumerate(ref["residuals"])}
    for r in ref["residuals"]:
        r["id"] = ids[r["id"]]
    for r in ref["rejected_reasons"]:
        r["id"] = ids[r["id"]]
    ref["rejected"] = [ids[i] for i in ref["rejected"]]
    for old, new in ids.items():
        ref["warnings"] = [w.replace(f"pair '{old}'", f"pair '{new}'") for w in ref["warnings"]]
    assert report == ref


def test_deviation_matches_the_cli_pass(data, tmp_path):
    out = tmp_path / "dev.las"
    cli("deviation", "--piles", data["piles"], "--scan", data["scan"], "--out", out, "--quiet")
    las = laspy.read(out)
    xyz = np.ascontiguousarray(np.column_stack([laspy.read(data["scan"]).x, laspy.read(data["scan"]).y, laspy.read(data["scan"]).z]))
    r = tunnelscan.deviation(Alignment.from_file(data["piles"]), Profile.arch(), xyz)
    assert r.shape == (len(xyz), 4)
    for k, name in enumerate(["Station", "Lateral", "Vertical", "Deviation"]):
        assert np.array_equal(r[:, k], np.asarray(las[name]), equal_nan=True), name


def without_paths(v):
    return {k: x for k, x in v.items() if k not in ("svg", "csv", "dxf", "cover", "bim_cut_polylines", "terrain_polylines")}


def test_sections_match_the_cli(data, tmp_path):
    las = laspy.read(data["scan"])
    xyz = np.column_stack([las.x, las.y, las.z])
    got = tunnelscan.sections(Alignment.from_file(data["piles"]), Profile.arch(), xyz, np.array([25.0, 61.5]))
    ref = cli("section", "--piles", data["piles"], "--scan", data["scan"], "--at", "25,61.5", "--out", tmp_path, "--quiet")
    assert [without_paths(s) for s in got] == [without_paths(s) for s in ref]
    assert got[0]["points"] > 20


def test_scan_pass_with_a_range_matches_the_cli(data, tmp_path):
    a, p = Alignment.from_file(data["piles"]), Profile.arch()
    r = tunnelscan.scan_pass(a, p, data["scan"], 30.0, 70.0, stations=[10.0, 30.0, 50.0, 70.0], out=tmp_path / "part.laz")
    ref = cli("deviation", "--piles", data["piles"], "--scan", data["scan"], "--range", "30..70", "--out", tmp_path / "cli.laz", "--quiet")
    assert r["deviation"] == ref
    sec = cli("section", "--piles", data["piles"], "--scan", data["scan"], "--at", "10,30,50,70", "--range", "30..70", "--out", tmp_path, "--quiet")
    assert [s["station"] for s in r["sections"]] == [30.0, 50.0]
    assert r["sections"] == [{k: x for k, x in s.items() if k not in ("svg", "csv", "cover", "bim_cut_polylines", "terrain_polylines")} for s in sec]
    assert np.array_equal(np.asarray(laspy.read(tmp_path / "part.laz")["Deviation"]), np.asarray(laspy.read(tmp_path / "cli.laz")["Deviation"]))


def shield_scan(tmp_path):
    """A straight shield tunnel along +x (u = y, v = z): circle R = 2.75 m,
    rings of 1.2 m from station 2 with the ring from 4.4 moved 10 mm left,
    written as a LAS; returns the files and the points."""
    (tmp_path / "axis.csv").write_text("station,x,y,z\n0,0,0,0\n10,10,0,0\n20,20,0,0\n")
    (tmp_path / "circle.toml").write_text('kind = "circle"\nradius = 2.75\nlining_thickness = 0.3\ninvert = -2.0\n')
    rng = np.random.default_rng(5)
    x = rng.uniform(1.0, 8.0, 30_000)
    t = np.radians(rng.uniform(-135.0, 135.0, x.size))
    r = 2.75 + rng.normal(0.0, 0.0005, x.size)
    du = np.where((x >= 4.4) & (x < 5.6), 0.01, 0.0)
    h = laspy.LasHeader(point_format=1, version="1.2")
    h.scales, h.offsets = np.array([0.0001] * 3), np.zeros(3)
    las = laspy.LasData(h)
    las.x, las.y, las.z = x, du + r * np.sin(t), r * np.cos(t)
    las.write(tmp_path / "scan.las")
    back = laspy.read(tmp_path / "scan.las")
    return tmp_path / "axis.csv", tmp_path / "circle.toml", tmp_path / "scan.las", np.column_stack([back.x, back.y, back.z])


def test_rings_match_the_cli(tmp_path):
    axis, circle, scan, xyz = shield_scan(tmp_path)
    joints = "0,72,144,216,288"
    cli("rings", "--alignment", axis, "--profile", circle, "--ring-width", "1.2", "--first-station", "2", "--joints-deg", joints,
        "--scan", scan, "--out", tmp_path / "out", "--quiet")
    with open(tmp_path / "out" / "rings.csv", newline="") as f:
        ref = list(csv.DictReader(f))
    got = tunnelscan.rings(Alignment.from_file(axis), Profile.from_file(circle), xyz, 1.2, 2.0, joints_deg=[float(j) for j in joints.split(",")])
    assert len(got["ring"]) == len(ref) > 10
    assert got["ring"].dtype == np.int64 and got["offset_u"].dtype == np.float64
    for name in ("ring", "points"):
        assert got[name].tolist() == [int(row[name]) for row in ref], name
    for name in ("station", "offset_u", "offset_v", "diameter_h", "diameter_v", "major", "minor", "major_axis_deg", "ovality", "rms", "coverage_deg"):
        want = np.array([float(row[name]) if row[name] != "" else np.nan for row in ref])
        # rings.csv prints each f64 in its shortest round-trip form: equal to the bit.
        assert np.array_equal(got[name], want, equal_nan=True), name
    for name in ("fit", "reason"):
        assert got[name] == [row[name] or None for row in ref], name
    # The planted offset, and the rings beyond the scan null with a reason.
    moved = got["ring"].tolist().index(3)
    assert abs(got["offset_u"][moved] - 0.01) < 0.001
    assert np.isnan(got["offset_u"][-1]) and got["fit"][-1] is None and got["reason"][-1]
    # The joints: joints.csv has a row per sector, the joint's columns repeated.
    with open(tmp_path / "out" / "joints.csv", newline="") as f:
        jref = list(csv.DictReader(f))
    joints, sectors = got["joints"], got["sectors"]
    assert len(sectors["joint"]) == len(jref) > len(joints["ring"]) > 10
    assert sectors["joint"].dtype == np.int64 and joints["max_step"].dtype == np.float64
    num = lambda v: float(v) if v != "" else np.nan
    k = sectors["joint"]
    assert [joints["kind"][j] for j in k] == [row["kind"] for row in jref]
    assert joints["ring"][k].tolist() == [int(row["ring"]) for row in jref]
    for name in ("station", "angle_deg", "max_step", "max_step_deg"):
        assert np.array_equal(joints[name][k], np.array([num(row[name]) for row in jref]), equal_nan=True), name
    for name in ("from_deg", "to_deg", "step"):
        assert np.array_equal(sectors[name], np.array([num(row[name]) for row in jref]), equal_nan=True), name
    assert sectors["points"].tolist() == [int(row["points"]) for row in jref]
    ring_rows = [i for i, row in enumerate(jref) if row["kind"] == "ring"]
    assert joints["next_ring"][k[ring_rows]].tolist() == [int(jref[i]["next_ring"]) for i in ring_rows]
    # The step at the moved ring's start face: its points stand 10 mm to the
    # left (+u), so their radial distance is 0.01 sin(angle) larger (crown-
    # based angle, u = r sin): per sector within 1 mm, the max |step| 10 mm.
    j = joints["ring"].tolist().index(2)
    assert joints["kind"][j] == "ring" and joints["next_ring"][j] == 3
    mine = (sectors["joint"] == j) & ~np.isnan(sectors["step"])
    mid = np.radians(0.5 * (sectors["from_deg"][mine] + sectors["to_deg"][mine]))
    assert mine.sum() > 20 and np.max(np.abs(sectors["step"][mine] - 0.01 * np.sin(mid))) < 0.001
    assert abs(abs(joints["max_step"][j]) - 0.01) < 0.001 and abs(abs(joints["max_step_deg"][j]) - 90) <= 30
    assert got["counts"]["kept"] > 20_000 and got["counts"]["flagged"] == 0


def test_rings_from_a_ring_log_and_labels(tmp_path):
    axis, circle, scan, xyz = shield_scan(tmp_path)
    log = tmp_path / "log.csv"
    log.write_text("ring,station,key_deg\n7,2.0,0\n8,3.2,30\n9,4.4,0\n")
    a, p = Alignment.from_file(axis), Profile.from_file(circle)
    got = tunnelscan.rings(a, p, xyz, ring_width=1.2, rings=log, joints_deg=[0, 180])
    assert got["ring"].tolist() == [7, 8, 9]
    assert np.allclose(got["station"], [2.6, 3.8, 5.0])
    assert abs(got["offset_u"][2] - 0.01) < 0.001 and abs(got["offset_u"][0]) < 0.001
    # Labels, against the closed form: the straight axis along +x gives
    # station = x, u = y, v = z; joints at 0 and 180 degrees rotated by the key.
    ring, segment = tunnelscan.ring_labels(a, p, xyz, ring_width=1.2, rings=log, joints_deg=[0, 180])
    assert ring.dtype == np.uint32 and segment.dtype == np.uint32 and len(ring) == len(xyz)
    s, u, v = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    faces = np.array([2.0, 3.2, 4.4, 5.6])
    off_face = np.min(np.abs(s[:, None] - faces), axis=1) > 1e-6
    want = np.select([s < 2.0, s < 3.2, s < 4.4, s < 5.6], [tunnelscan.LABEL_NONE, 7, 8, 9], tunnelscan.LABEL_NONE)
    assert np.array_equal(ring[off_face], want[off_face])
    key = np.where((s >= 3.2) & (s < 4.4), 30.0, 0.0)
    rel = (np.degrees(np.arctan2(u, v)) - key) % 360.0  # around the design centre
    lining = (s >= 2.0) & (s < 5.6)
    want = np.where(lining, np.where(rel < 180.0, 1, 2), tunnelscan.LABEL_NONE)
    clear = off_face & (np.abs(((rel + 90.0) % 180.0) - 90.0) > 0.5)
    assert np.array_equal(segment[clear], want[clear])
    assert (segment == tunnelscan.LABEL_NONE).sum() == (ring == tunnelscan.LABEL_NONE).sum()


def test_axis_from_the_scan_follows_the_simulated_centreline(data, tmp_path):
    # A scan of the arch along the piles with no deformation: the as-built
    # axis with the design and the arch template lies on the design axis.
    scan = tmp_path / "axis_scan.las"
    cli("simulate", "--piles", data["piles"], "--out", scan, "--pairs", tmp_path / "p.csv", "--truth", tmp_path / "t.json",
        "--transform", "identity", "--setup-every", "20", "--step-deg", "1.5", "--max-range", "25", "--seed", "3")
    las = laspy.read(scan)
    xyz = np.column_stack([las.x, las.y, las.z])
    design = Alignment.from_file(str(data["piles"]))
    built = tunnelscan.axis(xyz, design=design, profile=Profile.arch(), every=1.0)
    assert isinstance(built, Alignment) and built.start < 10.0 and built.end > 110.0
    for s in range(10, 111, 10):
        o, g = built.frame(float(s))[0], design.frame(float(s))
        d = o - g[0]
        assert abs(d @ g[2]) < 0.002 and abs(d @ g[3]) < 0.002, (s, d @ g[2], d @ g[3])


def test_results_are_python_objects(data, tmp_path):
    # The library's serialised values, as the CLI's JSON reads back: dicts,
    # lists, floats, ints, bools and None, not JSON text.
    with open(data["pairs"]) as f:
        rows = list(csv.DictReader(f))
    scan = np.array([[float(r[f"scan_{k}"]) for k in "xyz"] for r in rows])
    bim = np.array([[float(r[f"bim_{k}"]) for k in "xyz"] for r in rows])
    m, report = tunnelscan.register(scan, bim)
    assert isinstance(report, dict) and type(report["rms"]) is float and type(report["dof"]) is int
    assert report["matrix"] == m.ravel().tolist() and isinstance(report["residuals"], list)
    assert {type(r) for r in report["residuals"]} == {dict} and type(report["warnings"]) is list
    a, p = Alignment.from_file(data["piles"]), Profile.arch()
    # Stations as a list as well as an array.
    secs = tunnelscan.sections(a, p, sample_points(data["scan"], every=3), [25.0, 61.5])
    assert isinstance(secs, list) and [type(s) for s in secs] == [dict, dict]
    assert type(secs[0]["station"]) is float and type(secs[0]["points"]) is int and secs[0]["station"] == 25.0
    r = tunnelscan.scan_pass(a, p, data["scan"], stations=[25.0])
    assert sorted(r) == ["deviation", "points_read", "sections"]
    assert type(r["points_read"]) is int and r["points_read"] == len(laspy.read(data["scan"]).x)
    d = r["deviation"]
    assert type(d["points"]) is int and type(d["mean"]) is float and type(d["raw_path"]) is bool and d["outside_range"] == 0
    assert r["sections"][0]["station"] == 25.0
    # A summary with no point counted (all flagged: farther than 1 mm from
    # the centreline) has None (JSON null) statistics.
    far = tunnelscan.scan_pass(a, p, data["scan"], max_distance=1e-3)["deviation"]
    assert far["in_band"] == 0 and far["flagged"] == far["points"] and far["mean"] is None and far["max_outward"] is None


def test_merge_of_summaries_is_the_whole_scan_summary(data):
    # The library's merge of three range passes against the one pass.
    a, p = Alignment.from_file(data["piles"]), Profile.arch()
    one = tunnelscan.scan_pass(a, p, data["scan"])["deviation"]
    parts = [tunnelscan.scan_pass(a, p, data["scan"], lo, hi)["deviation"] for lo, hi in [(None, 30.0), (30.0, 70.0), (70.0, None)]]
    m = tunnelscan.merge_deviation_summaries(parts)
    assert sorted(m) == sorted(one)
    for key in ("points", "outside_range", "flagged", "in_band", "max_outward", "max_inward", "raw_path", "skipped_invalid"):
        assert m[key] == one[key], key
    assert m["mean"] == pytest.approx(one["mean"], rel=1e-12, abs=1e-15)
    assert m["rms"] == pytest.approx(one["rms"], rel=1e-12)
    # The order of the parts does not matter; a tuple is a sequence too.
    assert tunnelscan.merge_deviation_summaries(tuple(reversed(parts)))["in_band"] == one["in_band"]
    with pytest.raises(InvalidParameterError, match="at least one"):
        tunnelscan.merge_deviation_summaries([])
    with pytest.raises(InvalidParameterError, match=r"summaries\[1\].*outside_range"):
        tunnelscan.merge_deviation_summaries([parts[0], {k: v for k, v in parts[1].items() if k != "outside_range"}])
    with pytest.raises(InvalidParameterError, match="overlap"):
        tunnelscan.merge_deviation_summaries([one, one])


KINDS = [IoError, ParseError, InvalidParameterError, StationOutOfRangeError, OutsideAlignmentError, DegenerateError,
         NoConvergenceError, LasError]


def test_exception_classes_mirror_the_library_error_kinds():
    # One class per variant of tunnelscan::Error, all TunnelscanErrors and so
    # ValueErrors (what every error was before); a file's error is an OSError too.
    assert len(set(KINDS)) == 8
    for k in KINDS:
        assert issubclass(k, TunnelscanError) and issubclass(k, ValueError) and k.__module__ == "tunnelscan.errors", k
    assert issubclass(IoError, OSError) and not issubclass(ParseError, OSError)
    assert sorted(tunnelscan.errors.__all__) == sorted([k.__name__ for k in KINDS] + ["TunnelscanError"])
    # Dask ships a worker's exception back pickled: class and message survive.
    with pytest.raises(IoError) as e:
        Profile.from_file("/nonexistent/p.toml")
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is IoError and str(back) == str(e.value) and "/nonexistent/p.toml" in str(back)


def text(d, name, content):
    """A file of ``content`` in the session's directory."""
    path = d["dir"] / name
    path.write_text(content)
    return path


# One bad input per binding: the library's message, raised as the exception
# of its kind of error (tunnelscan::Error's variant).
BAD = [
    ("Alignment.from_piles", lambda d: Alignment.from_piles(np.array([[0, 0, 0, 0], [0, 1, 0, 0.0]])), InvalidParameterError, "station"),
    ("Alignment.from_piles shape", lambda d: Alignment.from_piles(np.zeros((3, 3))), InvalidParameterError, "(n, 4)"),
    ("Alignment.from_file", lambda d: Alignment.from_file(d["dir"] / "missing.csv"), IoError, "missing.csv"),
    ("Alignment.locate", lambda d: Alignment.from_file(d["piles"]).locate(np.zeros((2, 2))), InvalidParameterError, "(n, 3)"),
    ("Alignment.frame", lambda d: Alignment.from_file(d["piles"]).frame(1e6), StationOutOfRangeError, "1000000"),
    ("Alignment.frame plane", lambda d: Alignment.from_file(d["piles"]).frame(1.0, "sideways"), InvalidParameterError, "sideways"),
    ("Profile.arch", lambda d: Profile.arch(lining_thickness=9.0), InvalidParameterError, "lining_thickness"),
    ("Profile.from_file", lambda d: Profile.from_file(d["dir"] / "nope.toml"), IoError, "nope.toml"),
    ("sweep", lambda d: tunnelscan.sweep(Alignment.from_file(d["piles"]), Profile.arch(), unit_length=-1.0), InvalidParameterError, "unit"),
    ("register", lambda d: tunnelscan.register(np.zeros((2, 3)), np.zeros((2, 3))), InvalidParameterError, "pair"),
    ("register lengths", lambda d: tunnelscan.register(np.zeros((4, 3)), np.zeros((3, 3))), InvalidParameterError, "as many points"),
    ("deviation", lambda d: tunnelscan.deviation(Alignment.from_file(d["piles"]), Profile.arch(), np.zeros((4, 3)), max_distance=-1.0), InvalidParameterError, "max_distance"),
    ("sections", lambda d: tunnelscan.sections(Alignment.from_file(d["piles"]), Profile.arch(), np.zeros((1, 3)), np.array([999.0])), StationOutOfRangeError, "999"),
    ("scan_pass", lambda d: tunnelscan.scan_pass(Alignment.from_file(d["piles"]), Profile.arch(), d["dir"] / "none.las"), IoError, "none.las"),
    ("rings", lambda d: tunnelscan.rings(Alignment.from_file(d["piles"]), Profile.arch(), np.zeros((1, 3)), 1.2, 0.0), InvalidParameterError, "circle"),
    ("rings layout", lambda d: tunnelscan.rings(Alignment.from_file(d["piles"]), Profile.arch(), np.zeros((1, 3))), InvalidParameterError, "ring_width"),
    ("rings log", lambda d: tunnelscan.rings(Alignment.from_file(d["piles"]), Profile.arch(), np.zeros((1, 3)), rings=d["dir"] / "nolog.csv"), IoError, "nolog.csv"),
    ("ring_labels", lambda d: tunnelscan.ring_labels(Alignment.from_file(d["piles"]), Profile.arch(), np.zeros((1, 3)), 1.2, 0.0), InvalidParameterError, "circle"),
    ("ring_labels number", lambda d: tunnelscan.ring_labels(Alignment.from_file(d["piles"]), Profile.arch(), np.zeros((1, 3)), 1.2, 0.0, first_ring=-1), InvalidParameterError, "ring number = -1"),
    ("axis", lambda d: tunnelscan.axis(np.zeros((10, 3))), DegenerateError, "fewer than 1000"),
    ("scan_pass range", lambda d: tunnelscan.scan_pass(Alignment.from_file(d["piles"]), Profile.arch(), d["scan"], 50.0, 10.0), InvalidParameterError, "from < to"),
    ("Alignment.from_file CSV", lambda d: Alignment.from_file(text(d, "bad.csv", "station,x,y,z\n0,a,0,0\n")), ParseError, "bad.csv, line 2"),
    ("Profile.from_file TOML", lambda d: Profile.from_file(text(d, "bad.toml", "kind = [")), ParseError, "bad.toml, line 1"),
    ("Alignment.locate outside", lambda d: Alignment.from_file(d["piles"]).locate(np.array([[0.0, 0.0, 0.0]])), OutsideAlignmentError, "outside the alignment"),
    ("register collinear", lambda d: tunnelscan.register(np.outer([0.0, 1.0, 2.0], [1, 2, 3]), np.outer([0.0, 1.0, 2.0], [1, 2, 3])), DegenerateError, "collinear"),
    ("scan_pass LAS", lambda d: tunnelscan.scan_pass(Alignment.from_file(d["piles"]), Profile.arch(), text(d, "bad.las", "LASF" + "\0" * 300)), LasError, "bad.las"),
]


@pytest.mark.parametrize("name,call,kind,says", BAD, ids=[b[0] for b in BAD])
def test_bad_input_raises_the_library_message(data, name, call, kind, says):
    with pytest.raises(TunnelscanError) as e:
        call(data)
    assert type(e.value) is kind, (type(e.value), str(e.value))
    assert says in str(e.value), str(e.value)
