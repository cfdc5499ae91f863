"""Points per second of tunnelscan.dask on a LocalCluster of 1 and 2 workers
(one thread each): the deviation pass and 10 sections over a simulated scan.

    python3 python/benches/dask_bench.py [SCAN.las PILES.csv]

Without arguments it simulates a scan with the CLI (target/debug/tunnelscan,
or $TUNNELSCAN_BIN) in a temporary directory."""

import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import distributed

import tunnelscan.dask as tsd


def simulate(d):
    root = pathlib.Path(__file__).resolve().parents[2]
    exe = os.environ.get("TUNNELSCAN_BIN", str(root / "target" / "debug" / "tunnelscan"))
    piles = d / "piles.csv"
    piles.write_text("station,x,y,z\n" + "".join(f"{20 * i},{20 * i},0,0\n" for i in range(16)))
    scan = d / "scan.las"
    subprocess.run([exe, "simulate", "--piles", piles, "--out", scan, "--pairs", d / "p.csv", "--truth", d / "t.json",
                    "--transform", "identity", "--setup-every", "10", "--step-deg", "0.5"], check=True, capture_output=True)
    return scan, piles


def main():
    tmp = tempfile.TemporaryDirectory()
    scan, piles = (sys.argv[1], sys.argv[2]) if len(sys.argv) > 2 else simulate(pathlib.Path(tmp.name))
    import tunnelscan

    a = tunnelscan.Alignment.from_file(str(piles))
    stations = [a.start + (k + 0.5) * (a.end - a.start) / 10 for k in range(10)]
    bounds = [a.start + k * (a.end - a.start) / 4 for k in range(5)]
    parts = tsd.partitions([str(scan)], tsd.Job(alignment=str(piles), stations=stations), bounds)
    for workers in (1, 2):
        with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            tsd.run(client, parts[:1])  # warm the workers (imports)
            t0 = time.perf_counter()
            merged = tsd.run(client, parts)[str(scan)]
            dt = time.perf_counter() - t0
        n = merged["deviation"]["points"]
        print(json.dumps({"workers": workers, "points": n, "partitions": len(parts), "seconds": round(dt, 3), "points_per_second": round(n / dt)}))


if __name__ == "__main__":
    main()
