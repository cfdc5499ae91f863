"""End-to-end tests of the tunnelscan PDAL stages, run by ctest when PDAL is
found. Each test runs the real `pdal` application on pipelines and checks the
stages' output against independent truth: the tunnelscan CLI on the same
inputs, closed-form section coordinates computed here with numpy from the
frame the CLI reports, and PDAL's own filters.transformation.

Environment: PDAL (the pdal application), PDAL_DRIVER_PATH (the directory of
the built stages), TUNNELSCAN (the tunnelscan CLI), SHARED_DATA (the
directory of the real LAS files; tests that need it skip without it, or
fail when TUNNELSCAN_TEST_DATA=required, as under CI).
"""

import json
import os
import subprocess
import tempfile
import unittest
from pathlib import Path

import laspy
import numpy as np

PDAL = os.environ.get("PDAL", "pdal")
TUNNELSCAN = os.environ.get("TUNNELSCAN", "tunnelscan")
SHARED = Path(os.environ.get("SHARED_DATA", "/nonexistent"))
AUTZEN = SHARED / "pdal" / "las_autzen_trim.las"
AUTZEN_LAZ = SHARED / "pdal" / "laz_autzen_trim.laz"

STAGES = ["filters.tunnelstation", "filters.tunnelsection", "filters.tunnelregister", "filters.tunnelring"]


def run(args, check=True):
    p = subprocess.run(args, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
    return p


def pipeline(tmp, stages, stream=False, name="pipeline.json", check=True):
    path = Path(tmp) / name
    path.write_text(json.dumps(stages))
    meta = Path(tmp) / (name + ".meta.json")
    args = [PDAL, "pipeline", str(path), "--metadata", str(meta)]
    args.append("--stream" if stream else "--nostream")
    p = run(args, check=check)
    return p, (json.loads(meta.read_text()) if meta.exists() and p.returncode == 0 else None)


def write_piles(tmp):
    """A gently curved, graded centreline across Autzen's extent (x 636000 to
    637180 m, y about 849216 m): piles every 50 m on a circle of radius 3 km."""
    r = 3000.0
    s = np.arange(0.0, 1150.0 + 1e-9, 50.0)
    th = s / r
    x = 636010.0 + r * np.sin(th)
    y = 849100.0 + r * (1.0 - np.cos(th))
    z = 420.0 + 0.01 * s
    path = Path(tmp) / "piles.csv"
    with open(path, "w") as f:
        f.write("station,x,y,z\n")
        for row in zip(s, x, y, z):
            f.write("%.3f,%.6f,%.6f,%.6f\n" % row)
    return path


def write_profile(tmp):
    path = Path(tmp) / "profile.toml"
    path.write_text('kind = "straight-wall-arch"\nwall_height = 1.56\narch_radius = 4.2\n'
                    'road_width = 7.0\nlining_thickness = 0.2\n')
    return path


def frame(piles, station, plane):
    out = run([TUNNELSCAN, "frame", "--piles", str(piles), "--at", repr(station), "--plane", plane]).stdout
    return json.loads(out)


REQUIRED = os.environ.get("TUNNELSCAN_TEST_DATA") == "required"


def needs_data(test):
    if REQUIRED:
        def check(self):
            self.assertTrue(AUTZEN.exists(), f"{AUTZEN} not found and TUNNELSCAN_TEST_DATA=required")
            test(self)
        check.__name__ = test.__name__
        return check
    return unittest.skipUnless(AUTZEN.exists(), f"{AUTZEN} not found")(test)


class Drivers(unittest.TestCase):
    def test_drivers_lists_the_four_stages(self):
        out = run([PDAL, "--drivers"]).stdout
        for s in STAGES:
            self.assertIn(s, out)

    def test_options_document_every_option(self):
        expected = {
            "filters.tunnelstation": ["piles", "profile", "plane", "max_distance"],
            "filters.tunnelsection": ["piles", "stations", "every", "from", "to", "thickness", "extent", "plane"],
            "filters.tunnelregister": ["pairs", "pairs_text", "robust", "scale"],
            "filters.tunnelring": ["piles", "alignment", "profile", "ring_width", "first_station", "first_ring", "rings",
                                   "joints_deg", "plane", "band", "bed_margin"],
        }
        for stage, options in expected.items():
            out = run([PDAL, "--options", stage]).stdout
            for o in options:
                self.assertRegex(out, rf"\b{o}\b", f"{stage} does not document '{o}'")


class Station(unittest.TestCase):
    @needs_data
    def test_station_matches_the_cli_deviation_pass_in_both_modes(self):
        with tempfile.TemporaryDirectory() as tmp:
            piles, profile = write_piles(tmp), write_profile(tmp)
            cli_out = Path(tmp) / "cli.las"
            # Autzen spans ~1.2 km: compare every point, not only those within
            # the default 50 m of the centreline.
            run([TUNNELSCAN, "deviation", "--piles", piles, "--profile", profile, "--scan", AUTZEN,
                 "--out", cli_out, "--max-distance", "2000", "--quiet"])
            cli = laspy.read(cli_out)
            for stream in (False, True):
                out = Path(tmp) / f"pdal-{stream}.las"
                _, meta = pipeline(tmp, [
                    str(AUTZEN),
                    {"type": "filters.tunnelstation", "piles": str(piles), "profile": str(profile),
                     "max_distance": 2000},
                    {"type": "writers.las", "filename": str(out), "extra_dims": "all", "forward": "all"},
                ], stream=stream)
                got = laspy.read(out)
                self.assertEqual(len(got.points), len(cli.points))
                for dim in ("Station", "Lateral", "Vertical", "Deviation"):
                    a, b = np.asarray(got[dim]), np.asarray(cli[dim])
                    np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=dim)
                    ok = ~np.isnan(a)
                    self.assertGreater(ok.sum(), 100_000)
                    np.testing.assert_allclose(a[ok], b[ok], rtol=0, atol=1e-9, err_msg=dim)
                stage = meta["stages"]["filters.tunnelstation"]
                self.assertEqual(stage["points"], len(cli.points))

    @needs_data
    def test_max_distance_flags_far_points_with_nan_and_counts_them(self):
        with tempfile.TemporaryDirectory() as tmp:
            piles = write_piles(tmp)
            out = Path(tmp) / "out.las"
            _, meta = pipeline(tmp, [
                str(AUTZEN),
                {"type": "filters.tunnelstation", "piles": str(piles), "max_distance": 100},
                {"type": "writers.las", "filename": str(out), "extra_dims": "all"},
            ])
            las = laspy.read(out)
            lat, ver = np.asarray(las["Lateral"]), np.asarray(las["Vertical"])
            flagged = np.isnan(lat)
            self.assertNotIn("Deviation", list(las.point_format.extra_dimension_names))
            self.assertTrue(np.all(np.hypot(lat[~flagged], ver[~flagged]) <= 100))
            self.assertEqual(meta["stages"]["filters.tunnelstation"]["flagged"], int(flagged.sum()))
            self.assertGreater(flagged.sum(), 0)

    def test_max_distance_defaults_to_the_librarys_and_zero_is_the_librarys_error(self):
        # Without the option the stage takes the library's default (50 m, as
        # `tunnelscan deviation`): points 2 km off a straight, level
        # centreline along +x are flagged; with a limit beyond them they are
        # located (lateral = y, vertical = z); 0 is refused by the library,
        # which names the option.
        with tempfile.TemporaryDirectory() as tmp:
            piles = Path(tmp) / "piles.csv"
            piles.write_text("station,x,y,z\n0,0,0,0\n100,100,0,0\n")
            out = Path(tmp) / "out.csv"
            reader = {"type": "readers.faux", "mode": "ramp", "count": 3, "bounds": "([10,90],[2000,2000],[-5,-5])"}
            _, meta = pipeline(tmp, [reader, {"type": "filters.tunnelstation", "piles": str(piles)}, {"type": "writers.null"}],
                               name="default.json")
            self.assertEqual(meta["stages"]["filters.tunnelstation"]["flagged"], 3)
            _, meta = pipeline(tmp, [
                reader,
                {"type": "filters.tunnelstation", "piles": str(piles), "max_distance": 3000},
                {"type": "writers.text", "filename": str(out), "order": "X,Station,Lateral,Vertical",
                 "precision": 9, "keep_unspecified": False},
            ])
            rows = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
            np.testing.assert_allclose(rows[:, 1], rows[:, 0], atol=1e-9)
            np.testing.assert_allclose(rows[:, 2], 2000.0, atol=1e-9)
            np.testing.assert_allclose(rows[:, 3], -5.0, atol=1e-9)
            self.assertEqual(meta["stages"]["filters.tunnelstation"]["flagged"], 0)
            p, _ = pipeline(tmp, [reader, {"type": "filters.tunnelstation", "piles": str(piles), "max_distance": 0},
                                  {"type": "writers.null"}], name="zero.json", check=False)
            self.assertNotEqual(p.returncode, 0)
            self.assertIn("filters.tunnelstation: invalid max_distance = 0: must be > 0 metres", p.stderr)

    def test_faux_reader_through_station_to_text(self):
        with tempfile.TemporaryDirectory() as tmp:
            piles = Path(tmp) / "piles.csv"
            piles.write_text("station,x,y,z\n0,0,0,0\n100,100,0,0\n")
            out = Path(tmp) / "out.csv"
            pipeline(tmp, [
                {"type": "readers.faux", "mode": "ramp", "count": 11, "bounds": "([0,100],[2,2],[3,3])"},
                {"type": "filters.tunnelstation", "piles": str(piles)},
                {"type": "writers.text", "filename": str(out), "order": "X,Y,Z,Station,Lateral,Vertical",
                 "precision": 9, "keep_unspecified": False},
            ])
            rows = np.loadtxt(out, delimiter=",", skiprows=1)
            # A straight, level centreline along +x: station = x, lateral
            # (left) = y, vertical = z.
            np.testing.assert_allclose(rows[:, 3], rows[:, 0], atol=1e-9)
            np.testing.assert_allclose(rows[:, 4], 2.0, atol=1e-9)
            np.testing.assert_allclose(rows[:, 5], 3.0, atol=1e-9)


class Section(unittest.TestCase):
    @needs_data
    def test_section_keeps_exactly_the_slab_points_in_both_modes(self):
        stations = [200.0, 612.5]
        thickness, extent = 2.0, 60.0
        with tempfile.TemporaryDirectory() as tmp:
            piles = write_piles(tmp)
            src = laspy.read(AUTZEN)
            xyz = np.column_stack([np.asarray(src.x), np.asarray(src.y), np.asarray(src.z)])
            results = []
            for stream in (False, True):
                out = Path(tmp) / f"sec-{stream}.csv"
                _, meta = pipeline(tmp, [
                    str(AUTZEN),
                    {"type": "filters.tunnelsection", "piles": str(piles), "stations": stations,
                     "thickness": thickness, "extent": extent, "plane": "vertical"},
                    {"type": "writers.text", "filename": str(out),
                     "order": "X,Y,Z,SectionStation,SectionU,SectionV,SectionIndex", "precision": 9,
                     "keep_unspecified": False},
                ], stream=stream)
                results.append(np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2))
            np.testing.assert_array_equal(results[0], results[1])
            got = results[0]
            for k, s in enumerate(stations):
                f = frame(piles, s, "vertical")
                o, n = np.array(f["point"]), np.array(f["normal"])
                u_axis, v_axis = np.array(f["lateral_axis"]), np.array(f["up_axis"])
                d = xyz - o
                w = d @ n
                inside = (np.abs(w) <= thickness / 2) & (np.linalg.norm(d, axis=1) <= extent)
                mine = got[got[:, 6] == k]
                self.assertEqual(len(mine), int(inside.sum()), f"station {s}")
                self.assertGreater(len(mine), 10)
                expect = np.column_stack([d[inside] @ u_axis, d[inside] @ v_axis])
                order = np.lexsort((mine[:, 5], mine[:, 4]))
                eorder = np.lexsort((expect[:, 1], expect[:, 0]))
                np.testing.assert_allclose(mine[order, 4:6], expect[eorder], atol=1e-6)
                np.testing.assert_allclose(mine[:, 3], s)
            sections = meta["stages"]["filters.tunnelsection"]["sections"]
            self.assertEqual(sum(x["points"] for x in sections), len(got))

    @needs_data
    def test_section_and_station_stages_run_in_one_pipeline_without_colliding(self):
        # tunnelstation's per-point Station and tunnelsection's SectionStation
        # are different dimensions: both survive, and a slab point's own station
        # lies within half the slab thickness of its section's station, times
        # 1/(1 - extent/R) = 1.017 for the 50 m extent on the 3 km curve.
        with tempfile.TemporaryDirectory() as tmp:
            piles = write_piles(tmp)
            out = Path(tmp) / "both.csv"
            pipeline(tmp, [
                str(AUTZEN),
                {"type": "filters.tunnelstation", "piles": str(piles)},
                {"type": "filters.tunnelsection", "piles": str(piles), "stations": [300.0], "thickness": 1.0},
                {"type": "writers.text", "filename": str(out), "order": "Station,SectionStation",
                 "precision": 9, "keep_unspecified": False},
            ])
            got = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
            self.assertGreater(len(got), 10)
            np.testing.assert_allclose(got[:, 1], 300.0)
            self.assertLess(np.max(np.abs(got[:, 0] - 300.0)), 0.5 / (1 - 50.0 / 3000.0) + 1e-6)

    def test_stations_and_every_combine_as_in_the_cli(self):
        # As `tunnelscan section --at 12.5,30 --every 25 --from 10 --to 60`:
        # the grid 10, 35, 60 and the listed stations, sorted, 30 once. On a
        # straight centreline along +x the slab at s keeps the ramp point at
        # x = s (points 0.1 m apart, slab 0.05 m thick, the library's default).
        with tempfile.TemporaryDirectory() as tmp:
            piles = Path(tmp) / "piles.csv"
            piles.write_text("station,x,y,z\n0,0,0,0\n100,100,0,0\n")
            out = Path(tmp) / "out.csv"
            want = [10.0, 12.5, 30.0, 35.0, 60.0]
            for stream in (False, True):
                _, meta = pipeline(tmp, [
                    {"type": "readers.faux", "mode": "ramp", "count": 1001, "bounds": "([0,100],[1,1],[2,2])"},
                    {"type": "filters.tunnelsection", "piles": str(piles), "stations": [30.0, 12.5], "every": 25.0,
                     "from": 10.0, "to": 60.0},
                    {"type": "writers.text", "filename": str(out), "order": "X,SectionStation,SectionU,SectionV,SectionIndex",
                     "precision": 9, "keep_unspecified": False},
                ], stream=stream, name=f"combined-{stream}.json")
                rows = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
                np.testing.assert_allclose(rows[:, 1], want, atol=1e-9)
                np.testing.assert_allclose(rows[:, 0], want, atol=1e-9)
                np.testing.assert_allclose(rows[:, 2:4], [[1.0, 2.0]] * len(want), atol=1e-9)
                np.testing.assert_array_equal(rows[:, 4], np.arange(len(want)))
                sections = meta["stages"]["filters.tunnelsection"]["sections"]
                self.assertEqual([x["station"] for x in sections], want)
                self.assertEqual([x["points"] for x in sections], [1] * len(want))

    def test_bad_options_fail_with_a_message_naming_the_option(self):
        with tempfile.TemporaryDirectory() as tmp:
            piles = Path(tmp) / "piles.csv"
            piles.write_text("station,x,y,z\n0,0,0,0\n100,100,0,0\n")
            faux = {"type": "readers.faux", "mode": "ramp", "count": 3, "bounds": "([0,100],[0,0],[0,0])"}
            cases = [
                ({"type": "filters.tunnelsection", "piles": str(piles), "stations": [10], "plane": "sideways"}, "plane"),
                ({"type": "filters.tunnelsection", "piles": str(piles), "stations": [500]}, "stations"),
                ({"type": "filters.tunnelsection", "piles": str(piles)}, "every"),
                ({"type": "filters.tunnelsection", "piles": str(piles), "stations": [10], "thickness": -1}, "thickness"),
                ({"type": "filters.tunnelstation", "piles": str(Path(tmp) / "missing.csv")}, "missing.csv"),
                ({"type": "filters.tunnelstation", "piles": str(piles), "max_distance": -2}, "max_distance"),
                ({"type": "filters.tunnelregister", "pairs": "nonsense"}, "pairs"),
            ]
            for i, (stage, word) in enumerate(cases):
                p, _ = pipeline(tmp, [faux, stage, {"type": "writers.text", "filename": str(Path(tmp) / "x.csv")}],
                                name=f"bad{i}.json", check=False)
                self.assertNotEqual(p.returncode, 0, stage)
                self.assertIn(word, p.stderr, stage)


NONE = 4294967295  # TUNNELSCAN_LABEL_NONE


def shield_tunnel(tmp):
    """A straight shield tunnel along +x at georeferenced coordinates
    (station = x - 500000, u = y - 4000000, v = z - 100): circle R = 2.75 m
    with a track bed at v = -2, and its points: on the lining between
    stations 1 and 19 at every angle (slightly off the circle), on the bed,
    and a few before the first ring. Returns the files and the points."""
    x0, y0, z0 = 500000.0, 4000000.0, 100.0
    piles = Path(tmp) / "axis.csv"
    piles.write_text(f"station,x,y,z\n0,{x0},{y0},{z0}\n10,{x0 + 10},{y0},{z0}\n20,{x0 + 20},{y0},{z0}\n")
    profile = Path(tmp) / "circle.toml"
    profile.write_text('kind = "circle"\nradius = 2.75\nlining_thickness = 0.3\ninvert = -2.0\n')
    rng = np.random.default_rng(21)
    n = 20000
    s = rng.uniform(1.0, 19.0, n)
    t = np.radians(rng.uniform(-180.0, 180.0, n))
    r = 2.75 + rng.uniform(-0.02, 0.02, n)
    u, v = r * np.sin(t), r * np.cos(t)
    bed = v < -1.9
    u[bed], v[bed] = rng.uniform(-1.5, 1.5, bed.sum()), -2.0
    xyz = np.column_stack([x0 + s, y0 + u, z0 + v])
    h = laspy.LasHeader(point_format=0, version="1.2")
    h.scales, h.offsets = np.array([0.0001] * 3), np.array([x0, y0, z0])
    las = laspy.LasData(h)
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    path = Path(tmp) / "shield.las"
    las.write(path)
    back = laspy.read(path)
    return piles, profile, path, np.column_stack([back.x - x0, back.y - y0, back.z - z0])


class Ring(unittest.TestCase):
    def labels(self, tmp, stage, stream, name):
        piles, profile, las, local = shield_tunnel(tmp)
        out = Path(tmp) / f"{name}.csv"
        _, meta = pipeline(tmp, [
            str(las),
            dict({"type": "filters.tunnelring", "piles": str(piles), "profile": str(profile)}, **stage),
            {"type": "writers.text", "filename": str(out), "order": "X,Y,Z,Ring,Segment", "precision": 4,
             "keep_unspecified": False},
        ], stream=stream, name=f"{name}.json")
        got = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
        return local, got, meta["stages"]["filters.tunnelring"]

    def test_ring_and_segment_of_every_point_in_both_modes(self):
        # Rings of 1.2 m from station 2 numbered from 101 (the layout runs to
        # the alignment's end: 16 rings, the last holding station 20); joints every 60 degrees from 15 (key 0):
        # the closed form is ring = 101 + floor((s - 2) / 1.2) for s >= 2,
        # segment = 1 + floor(((angle - 15) mod 360) / 60) for a point of the
        # lining (|r - R| <= 0.1, above the bed), angle = atan2(u, v).
        stage = {"ring_width": 1.2, "first_station": 2.0, "first_ring": 101, "joints_deg": [15, 75, 135, 195, 255, 315]}
        with tempfile.TemporaryDirectory() as tmp:
            results = []
            for stream in (False, True):
                local, got, meta = self.labels(tmp, stage, stream, f"ring-{stream}")
                results.append(got)
                self.assertEqual(len(got), len(local))
                s, u, v = local[:, 0], local[:, 1], local[:, 2]
                ring = np.where(s >= 2.0, 101 + np.floor((s - 2.0) / 1.2), NONE)
                angle = np.degrees(np.arctan2(u, v)) % 360.0
                rel = (angle - 15.0) % 360.0
                lining = (np.abs(np.hypot(u, v) - 2.75) <= 0.1) & (v >= -2.0 + 0.05) & (s >= 2.0)
                segment = np.where(lining, 1 + np.floor(rel / 60.0), NONE)
                # Points on a face or a joint (to 1e-6) may go either way.
                off_face = np.abs(((s - 2.0 + 0.6) % 1.2) - 0.6) > 1e-6
                np.testing.assert_array_equal(got[off_face, 3], ring[off_face])
                clear = off_face & (np.abs(((rel + 30.0) % 60.0) - 30.0) > 1e-6)
                np.testing.assert_array_equal(got[clear, 4], segment[clear])
                self.assertGreater((got[:, 4] == NONE).sum(), 1000)  # the bed and the points before ring 101
                self.assertEqual(meta["points"], len(local))
                self.assertEqual(meta["ringed"], int((ring != NONE).sum()))
                self.assertEqual(meta["rings"], 16)
            np.testing.assert_array_equal(results[0], results[1])

    def test_a_ring_log_with_keys_rotates_the_segments(self):
        with tempfile.TemporaryDirectory() as tmp:
            log = Path(tmp) / "log.csv"
            log.write_text("ring,station,key_deg\n7,5.0,0\n8,6.2,30\n")
            stage = {"rings": str(log), "ring_width": 1.2, "joints_deg": [0, 180]}
            local, got, meta = self.labels(tmp, stage, False, "log")
            s, u, v = local[:, 0], local[:, 1], local[:, 2]
            angle = np.degrees(np.arctan2(u, v)) % 360.0
            inside = (s >= 5.0) & (s < 7.4)
            off_face = np.min(np.abs(s[:, None] - np.array([5.0, 6.2, 7.4])), axis=1) > 1e-6
            np.testing.assert_array_equal(got[off_face, 3], np.where(inside, np.where(s < 6.2, 7, 8), NONE)[off_face])
            lining = inside & (np.abs(np.hypot(u, v) - 2.75) <= 0.1) & (v >= -1.95)
            key = np.where(s < 6.2, 0.0, 30.0)
            rel = (angle - key) % 360.0
            want = np.where(lining, np.where(rel < 180.0, 1, 2), NONE)
            clear = off_face & (np.abs(((rel + 90.0) % 180.0) - 90.0) > 1e-6)
            np.testing.assert_array_equal(got[clear, 4], want[clear])
            self.assertEqual(meta["rings"], 2)

    def test_bad_ring_options_name_the_option(self):
        with tempfile.TemporaryDirectory() as tmp:
            piles, profile, _, _ = shield_tunnel(tmp)
            arch = write_profile(tmp)
            log = Path(tmp) / "down.csv"
            log.write_text("ring,station\n1,5.0\n2,6.2\n3,6.0\n")
            faux = {"type": "readers.faux", "mode": "ramp", "count": 3, "bounds": "([500001,500010],[4000000,4000000],[100,100])"}
            base = {"type": "filters.tunnelring", "piles": str(piles), "profile": str(profile)}
            cases = [
                (dict(base), "ring_width"),
                (dict(base, first_station=2.0), "ring_width"),
                (dict(base, ring_width=0.0, first_station=2.0), "ring width"),
                (dict(base, rings=str(log)), "down.csv"),
                (dict(base, ring_width=1.2, first_station=2.0, profile=str(arch)), "circle"),
                (dict(base, ring_width=1.2, first_station=2.0, band=-1), "band"),
                (dict(base, ring_width=1.2, first_station=2.0, plane="sideways"), "plane"),
                (dict(base, ring_width=1.2, first_station=2.0, first_ring=-3), "ring number = -3"),
            ]
            for i, (stage, word) in enumerate(cases):
                p, _ = pipeline(tmp, [faux, stage, {"type": "writers.text", "filename": str(Path(tmp) / "x.csv")}],
                                name=f"badring{i}.json", check=False)
                self.assertNotEqual(p.returncode, 0, stage)
                self.assertIn(word, p.stderr, stage)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


class Register(unittest.TestCase):
    def write_pairs(self, tmp, xyz, r, t, outlier=None):
        path = Path(tmp) / "pairs.csv"
        rng = np.random.default_rng(7)
        picks = xyz[rng.choice(len(xyz), 9, replace=False)]
        with open(path, "w") as f:
            f.write("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n")
            for i, p in enumerate(picks):
                q = r @ p + t
                if i == outlier:
                    q = q + np.array([0.5, 0.0, 0.0])
                f.write(f"P{i}," + ",".join("%.9f" % v for v in (*p, *q)) + "\n")
        return path

    @needs_data
    def test_register_applies_the_pair_transform_and_its_matrix_reproduces_it(self):
        src = laspy.read(AUTZEN)
        xyz = np.column_stack([np.asarray(src.x), np.asarray(src.y), np.asarray(src.z)])
        r = rotation([0.2, -0.1, 1.0], 0.3)
        c = xyz.mean(axis=0)
        t = c - r @ c + np.array([12.0, -7.5, 1.25])
        with tempfile.TemporaryDirectory() as tmp:
            pairs = self.write_pairs(tmp, xyz, r, t)
            out = Path(tmp) / "reg.las"
            _, meta = pipeline(tmp, [
                str(AUTZEN),
                {"type": "filters.tunnelregister", "pairs": str(pairs)},
                {"type": "writers.las", "filename": str(out), "forward": "all", "offset_x": "auto",
                 "offset_y": "auto", "offset_z": "auto", "scale_x": 0.0001, "scale_y": 0.0001, "scale_z": 0.0001},
            ])
            got = laspy.read(out)
            expect = xyz @ r.T + t
            np.testing.assert_allclose(np.column_stack([got.x, got.y, got.z]), expect, atol=1e-4)
            stage = meta["stages"]["filters.tunnelregister"]
            self.assertLess(stage["rms"], 1e-6)
            matrix = [float(v) for v in stage["matrix"].split()]
            m = np.array(matrix).reshape(4, 4)
            np.testing.assert_allclose(m[:3, :3], r, atol=1e-9)
            np.testing.assert_allclose(m[:3, 3], t, atol=1e-6)
            self.assertEqual(len(stage["residuals"]), 9)

            again = Path(tmp) / "again.las"
            pipeline(tmp, [
                str(AUTZEN),
                {"type": "filters.transformation", "matrix": stage["matrix"]},
                {"type": "writers.las", "filename": str(again), "forward": "all", "offset_x": "auto",
                 "offset_y": "auto", "offset_z": "auto", "scale_x": 0.0001, "scale_y": 0.0001, "scale_z": 0.0001},
            ], name="again.json")
            ref = laspy.read(again)
            np.testing.assert_array_equal(np.asarray(ref.X), np.asarray(got.X))
            np.testing.assert_array_equal(np.asarray(ref.Y), np.asarray(got.Y))
            np.testing.assert_array_equal(np.asarray(ref.Z), np.asarray(got.Z))

            for stream in (False, True):
                txt = Path(tmp) / f"s{stream}.csv"
                pipeline(tmp, [
                    str(AUTZEN_LAZ if AUTZEN_LAZ.exists() else AUTZEN),
                    {"type": "filters.tunnelregister", "pairs": str(pairs)},
                    {"type": "writers.text", "filename": str(txt), "order": "X,Y,Z", "precision": 6,
                     "keep_unspecified": False},
                ], stream=stream, name=f"s{stream}.json")
            self.assertEqual((Path(tmp) / "sFalse.csv").read_text(), (Path(tmp) / "sTrue.csv").read_text())

    @needs_data
    def test_robust_mode_rejects_and_names_a_mispicked_pair(self):
        src = laspy.read(AUTZEN)
        xyz = np.column_stack([np.asarray(src.x), np.asarray(src.y), np.asarray(src.z)])
        r, t = rotation([0, 0, 1], 0.1), np.array([5.0, 2.0, -1.0])
        with tempfile.TemporaryDirectory() as tmp:
            pairs = self.write_pairs(tmp, xyz, r, t, outlier=4)
            _, meta = pipeline(tmp, [
                str(AUTZEN),
                {"type": "filters.tunnelregister", "pairs": str(pairs), "robust": True},
                {"type": "writers.null"},
            ])
            stage = meta["stages"]["filters.tunnelregister"]
            rejected = stage["rejected"]
            rejected = rejected if isinstance(rejected, list) else [rejected]
            self.assertEqual(rejected, ["P4"])
            self.assertLess(stage["rms"], 1e-6)

    def test_inline_pairs_are_accepted(self):
        rows = ["id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z"]
        pts = [(0, 0, 0), (10, 0, 0), (0, 10, 0), (0, 0, 10), (5, 5, 1)]
        for i, p in enumerate(pts):
            rows.append(f"p{i},{p[0]},{p[1]},{p[2]},{p[0] + 1},{p[1] + 2},{p[2] + 3}")
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "out.csv"
            _, meta = pipeline(tmp, [
                {"type": "readers.faux", "mode": "constant", "count": 2, "bounds": "([1,1],[1,1],[1,1])"},
                {"type": "filters.tunnelregister", "pairs_text": ";".join(rows)},
                {"type": "writers.text", "filename": str(out), "order": "X,Y,Z", "precision": 9,
                 "keep_unspecified": False},
            ])
            got = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
            np.testing.assert_allclose(got, [[2, 3, 4], [2, 3, 4]], atol=1e-9)


if __name__ == "__main__":
    unittest.main(verbosity=2)
