"""tunnelscan from Python: the Rust library's centreline, profile, sweep,
registration, deviation, sections and shield-tunnel ring fits and
Ring/Segment labels on numpy arrays, and the one pass over a LAS/LAZ file
restricted to a station range (the unit of work of :mod:`tunnelscan.dask`)
with the merge of its summaries.

Conventions are the library's (README, DESIGN): stations in metres along the
centreline; section coordinates ``u`` (lateral, positive to the left looking
towards increasing station) and ``v`` (up); deviations positive outside the
design intrados. Every default argument is the library's default.

Arrays of points are ``(n, 3)`` ``float64``; a C-contiguous array is read in
place, and array results are new numpy arrays that own the Rust buffers (no
copy). Other results (reports, section statistics, pass summaries) are the
library's serialised values as ``dict``/``list``/``float``/``int``/``str``/
``None``, with the keys and units of the CLI's JSON.

Errors raise the subclass of :class:`TunnelscanError` (a ``ValueError``) for
the library's kind of error (:mod:`tunnelscan.errors`: ``IoError``, also an
``OSError``, ``ParseError``, ``InvalidParameterError``, ...), with the
library's message.
"""

from .errors import (DegenerateError, InvalidParameterError, IoError, LasError, NoConvergenceError, OutsideAlignmentError,
                     ParseError, StationOutOfRangeError, TunnelscanError)
from ._tunnelscan import (LABEL_NONE, Alignment, Profile, axis, deviation, merge_deviation_summaries, register, ring_labels,
                          rings, scan_pass, sections, sweep)

__all__ = [
    "LABEL_NONE",
    "Alignment",
    "DegenerateError",
    "InvalidParameterError",
    "IoError",
    "LasError",
    "NoConvergenceError",
    "OutsideAlignmentError",
    "ParseError",
    "Profile",
    "StationOutOfRangeError",
    "TunnelscanError",
    "axis",
    "deviation",
    "merge_deviation_summaries",
    "register",
    "ring_labels",
    "rings",
    "scan_pass",
    "sections",
    "sweep",
]
