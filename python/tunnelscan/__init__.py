"""tunnelscan from Python: the Rust library's centreline, profile, sweep,
registration, deviation, sections and shield-tunnel ring fits and
Ring/Segment labels on numpy arrays, and the one pass over a LAS/LAZ file restricted to a station range
(the unit of work of
:mod:`tunnelscan.dask`).

Conventions are the library's (README, DESIGN): stations in metres along the
centreline; section coordinates ``u`` (lateral, positive to the left looking
towards increasing station) and ``v`` (up); deviations positive outside the
design intrados. Errors raise :class:`TunnelscanError` (a ``ValueError``) with
the library's message. Arrays of points are ``(n, 3)`` ``float64``; a
C-contiguous array is read in place, and results are new numpy arrays that own
the Rust buffers (no copy).
"""

import json as _json

from . import _tunnelscan
from ._tunnelscan import LABEL_NONE, Alignment, Profile, TunnelscanError, axis, deviation, ring_labels, rings, sweep

__all__ = [
    "LABEL_NONE",
    "Alignment",
    "Profile",
    "TunnelscanError",
    "axis",
    "deviation",
    "register",
    "ring_labels",
    "rings",
    "scan_pass",
    "sections",
    "sweep",
]


def register(scan, bim, weights=None, scale=False):
    """Scan→BIM rigid transform from control pairs (Kabsch/Umeyama with the
    reflection fix): ``(matrix, report)`` with the 4×4 row-major matrix (the
    layout of PDAL's ``filters.transformation``) and the report of
    ``tunnelscan register`` as a dict, with the same keys (``matrix``,
    ``rms``, ``max_residual``, ``sigma0``, ``dof``, ``det``, ``residuals``,
    ``conditioning``, ``warnings``, ...); pairs are identified by their row
    numbers ``"0"``, ``"1"``, ..."""
    matrix, report = _tunnelscan.register(scan, bim, weights, scale)
    return matrix, _json.loads(report)


def sections(alignment, profile, xyz, stations, thickness=0.05, extent=50.0, plane="normal", band=0.5, sector=10.0):
    """The statistics of the sections of the ``(n, 3)`` points at ``stations``
    (the ``section`` command's per-section fields), one dict per station."""
    return _json.loads(_tunnelscan.sections(alignment, profile, xyz, stations, thickness, extent, plane, band, sector))


def scan_pass(alignment, profile, path, range_from=None, range_to=None, stations=None, out=None, plane="normal",
              max_distance=50.0, band=0.5, thickness=0.05, extent=50.0, sector=10.0):
    """One pass over the LAS/LAZ file ``path`` restricted to the station range
    ``[range_from, range_to)`` (closed at the alignment's end; flagged points go
    with the range holding the alignment's start), as ``tunnelscan deviation
    --range`` and ``tunnelscan section --range`` do: returns
    ``{"deviation": summary, "sections": [stats of the stations in the range],
    "points_read": n}``; with ``out`` also writes the range's per-point
    LAS/LAZ."""
    text = _tunnelscan.scan_pass(alignment, profile, str(path), range_from, range_to,
                                 None if stations is None else [float(s) for s in stations],
                                 None if out is None else str(out), plane, max_distance, band, thickness, extent, sector)
    return _json.loads(text)
