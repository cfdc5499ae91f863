"""Station partitions of scan files fanned out over a Dask cluster.

A *partition* is a plain, picklable description of one unit of work — a scan
file and a station range ``[range_from, range_to)`` — and every worker runs
the Rust pass (:func:`tunnelscan.scan_pass`) on it, reading the file itself:
nothing but the description and the small JSON result crosses the network.
The merge (:func:`merge`) is a pure function of the partitions' results, in
partition order; the deviation summaries are merged by the library's one
merge (:func:`tunnelscan.merge_deviation_summaries`).

The range rule is the library's (``tunnelscan::scan::StationRange``): ranges
are half-open, the last one closed at the alignment's end; a point belongs to
the range of its station, a flagged point (no station) to the range holding
the alignment's start; a section to the range of its station, its slab cut
from every point of the file. So, for one file, the merged result of
:func:`partitions` equals the one-process pass: the counts, extremes and
section statistics exactly, the mean and RMS to rounding (sums of a different
grouping). Several files (tiles, or epochs) each get their own partitions;
the result is merged per file.

Example::

    from dask.distributed import Client, LocalCluster
    import tunnelscan, tunnelscan.dask as tsd

    job = tsd.Job(alignment="piles.csv", stations=list(range(100, 600, 10)))
    parts = tsd.partitions(["scan.laz"], job, bounds=[100, 250, 400, 600])
    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        results = tsd.run(client, parts)       # {"scan.laz": merged result}

On a real cluster, connect with ``Client("tcp://scheduler:8786")`` instead;
the scan files, the alignment and the profile must be at the same paths on
every worker (shared storage: NFS, a mounted bucket), since workers open them
by path.
"""

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence

import tunnelscan


@dataclass(frozen=True)
class Job:
    """What every partition computes (the options of ``tunnelscan
    deviation``/``section``): the alignment and profile files (``None``: the
    paper's arch), the stations of the sections, and, optionally, where
    per-point outputs go (``out_dir``: ``<stem>.<k>.laz`` per partition).
    The options of :func:`tunnelscan.scan_pass` left ``None`` are the
    library's defaults."""

    alignment: str
    profile: Optional[str] = None
    stations: Sequence[float] = field(default_factory=tuple)
    out_dir: Optional[str] = None
    plane: Optional[str] = None
    max_distance: Optional[float] = None
    band: Optional[float] = None
    thickness: Optional[float] = None
    extent: Optional[float] = None
    sector: Optional[float] = None

    def options(self) -> Dict[str, Any]:
        """The keyword arguments of :func:`tunnelscan.scan_pass` that are set."""
        names = ("plane", "max_distance", "band", "thickness", "extent", "sector")
        return {k: getattr(self, k) for k in names if getattr(self, k) is not None}


@dataclass(frozen=True)
class Partition:
    """One unit of work: ``scan`` restricted to ``[range_from, range_to)``
    (``None``: open end), the ``index``-th partition of that file."""

    scan: str
    index: int
    range_from: Optional[float]
    range_to: Optional[float]
    job: Job


def partitions(scans: Sequence[str], job: Job, bounds: Sequence[float]) -> List[Partition]:
    """The partitions of every file in ``scans`` between consecutive
    ``bounds`` (increasing stations); the first range is open below and the
    last open above, so every point of a file is in exactly one partition."""
    b = [float(x) for x in bounds]
    if len(b) < 2 or any(x >= y for x, y in zip(b, b[1:])):
        raise tunnelscan.InvalidParameterError(f"invalid bounds = {list(bounds)}: must be at least two strictly increasing stations")
    ranges = [(None if k == 0 else b[k], None if k == len(b) - 2 else b[k + 1]) for k in range(len(b) - 1)]
    return [Partition(str(s), k, lo, hi, job) for s in scans for k, (lo, hi) in enumerate(ranges)]


def run_partition(p: Partition) -> Dict[str, Any]:
    """Runs one partition (on a worker): the Rust pass over its range."""
    j = p.job
    alignment = tunnelscan.Alignment.from_file(j.alignment)
    profile = tunnelscan.Profile.from_file(j.profile) if j.profile else tunnelscan.Profile.arch()
    out = None
    if j.out_dir:
        import os

        stem = os.path.splitext(os.path.basename(p.scan))[0]
        out = os.path.join(j.out_dir, f"{stem}.{p.index}.laz")
    r = tunnelscan.scan_pass(alignment, profile, p.scan, p.range_from, p.range_to, stations=list(j.stations), out=out,
                             **j.options())
    r["partition"] = {"scan": p.scan, "index": p.index, "range_from": p.range_from, "range_to": p.range_to, "out": out}
    return r


def merge(results: Sequence[Dict[str, Any]]) -> Dict[str, Any]:
    """Merges the results of one file's partitions, in partition order: the
    deviation summaries by the library (:func:`tunnelscan.merge_deviation_summaries`:
    the whole file's summary, with the keys of one pass's) and the sections
    concatenated."""
    return {
        "deviation": tunnelscan.merge_deviation_summaries([r["deviation"] for r in results]),
        "sections": [s for r in results for s in r["sections"]],
        "outputs": [r["partition"]["out"] for r in results if r["partition"]["out"]],
    }


def run(client, parts: Sequence[Partition]) -> Dict[str, Dict[str, Any]]:
    """Runs ``parts`` on the cluster of ``client`` (a
    ``dask.distributed.Client``) and merges the results per file:
    ``{scan: merged}``. Each partition is one task; the workers run the Rust
    pass with the GIL released, so one worker per core (``threads_per_worker``
    may exceed 1: the pass is itself parallel)."""
    futures = client.map(run_partition, list(parts), pure=False)
    results = client.gather(futures)
    by_scan: Dict[str, List[Dict[str, Any]]] = {}
    for p, r in zip(parts, results):
        by_scan.setdefault(p.scan, []).append(r)
    return {scan: merge(sorted(rs, key=lambda r: r["partition"]["index"])) for scan, rs in by_scan.items()}
