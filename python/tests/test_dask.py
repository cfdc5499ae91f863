"""tunnelscan.dask on a LocalCluster of 2 workers equals the single-process
pass over the whole file (the CLI's `deviation` and `section` results), and
the merge is checked on its own."""

import os
import shutil

import pytest

import tunnelscan
import tunnelscan.dask as tsd

from conftest import cli

# Under TUNNELSCAN_TEST_DATA=required (.ci/test) a missing dask.distributed
# fails the run instead of skipping it.
if os.environ.get("TUNNELSCAN_TEST_DATA") == "required":
    import distributed
else:
    distributed = pytest.importorskip("distributed")

STATIONS = [5.0, 20.0, 35.0, 50.0, 65.0, 80.0, 95.0, 110.0]


def strip(s):
    return {k: x for k, x in s.items() if k not in ("svg", "csv", "cover", "bim_cut_polylines", "terrain_polylines")}


def test_local_cluster_equals_the_single_process_pass(data, tmp_path):
    # Two files (the scan and a copy: tiles or epochs), three partitions each.
    copy = tmp_path / "copy.las"
    shutil.copyfile(data["scan"], copy)
    scans = [str(data["scan"]), str(copy)]
    job = tsd.Job(alignment=str(data["piles"]), stations=STATIONS, out_dir=str(tmp_path))
    parts = tsd.partitions(scans, job, bounds=[0.0, 35.0, 80.0, 120.0])
    assert len(parts) == 6
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            merged = tsd.run(client, parts)
    assert sorted(merged) == sorted(scans)
    assert merged[scans[0]]["deviation"] == merged[scans[1]]["deviation"]
    assert merged[scans[0]]["sections"] == merged[scans[1]]["sections"]
    m = merged[scans[0]]
    one = cli("deviation", "--piles", data["piles"], "--scan", data["scan"], "--out", tmp_path / "one.laz", "--quiet")
    assert sorted(m["deviation"]) == sorted(one)
    for key in ("points", "outside_range", "flagged", "in_band", "max_outward", "max_inward", "raw_path", "skipped_invalid"):
        assert m["deviation"][key] == one[key], key
    assert m["deviation"]["mean"] == pytest.approx(one["mean"], rel=1e-12, abs=1e-15)
    assert m["deviation"]["rms"] == pytest.approx(one["rms"], rel=1e-12)
    sec = cli("section", "--piles", data["piles"], "--scan", data["scan"], "--at", ",".join(map(str, STATIONS)), "--out", tmp_path, "--quiet")
    assert m["sections"] == [strip(s) for s in sec]
    assert len(m["outputs"]) == 3


def test_merge_adds_counts_and_weights_means():
    # Two partitions of one scan of 6 points: 2 and 4 kept, the rest outside.
    r = lambda points, n, mean, rms, hi, lo, k: {
        "deviation": {"points": points, "outside_range": 6 - points, "flagged": 1, "in_band": n, "mean": mean, "rms": rms,
                      "max_outward": hi, "max_inward": lo, "raw_path": True, "skipped_invalid": 0},
        "sections": [{"station": float(k)}], "partition": {"out": None, "index": k}}
    m = tsd.merge([r(2, 1, 1.0, 1.0, 1.0, 0.0, 0), r(4, 3, -1.0, 2.0, 0.0, -2.0, 1)])
    d = m["deviation"]
    assert (d["points"], d["outside_range"], d["flagged"], d["in_band"]) == (6, 0, 2, 4)
    assert d["mean"] == pytest.approx((1.0 - 3.0) / 4)
    assert d["rms"] == pytest.approx(((1.0 + 3 * 4.0) / 4) ** 0.5)
    assert (d["max_outward"], d["max_inward"]) == (1.0, -2.0)
    assert d["raw_path"] is True and d["skipped_invalid"] == 0
    assert [s["station"] for s in m["sections"]] == [0.0, 1.0]
    # A partition with no point in the band (mean None) counts only its points.
    e = tsd.merge([r(2, 0, None, None, None, None, 0), r(4, 3, -1.0, 2.0, 0.0, -2.0, 1)])["deviation"]
    assert (e["in_band"], e["mean"], e["max_outward"]) == (3, -1.0, 0.0)
    # Partitions of different scans are refused by the library's merge.
    with pytest.raises(tunnelscan.InvalidParameterError, match="partition of the scan"):
        tsd.merge([r(2, 1, 1.0, 1.0, 1.0, 0.0, 0), {**r(4, 3, -1.0, 2.0, 0.0, -2.0, 1), "deviation": {
            **r(4, 3, -1.0, 2.0, 0.0, -2.0, 1)["deviation"], "outside_range": 5}}])


def test_partitions_refuse_bad_bounds():
    with pytest.raises(tunnelscan.InvalidParameterError, match="increasing"):
        tsd.partitions(["a.las"], tsd.Job(alignment="p.csv"), bounds=[10.0, 5.0])
