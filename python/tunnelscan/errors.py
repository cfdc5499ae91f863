"""The exceptions of tunnelscan: one class per kind of the library's error
(``tunnelscan::Error``), all under :class:`TunnelscanError`, itself a
``ValueError`` (what every error of the bindings was before there were
kinds). The message is the library's: it names the offending input (file,
line, parameter, value)."""

__all__ = [
    "DegenerateError",
    "InvalidParameterError",
    "IoError",
    "LasError",
    "NoConvergenceError",
    "OutsideAlignmentError",
    "ParseError",
    "StationOutOfRangeError",
    "TunnelscanError",
]


class TunnelscanError(ValueError):
    """An error of the tunnelscan library; the message names the input."""


class IoError(OSError, TunnelscanError):
    """A file could not be opened, read or written (also an ``OSError``);
    the message names the file and the system's cause."""

    # OSError first: its `__new__` is the one the instance layout needs, which
    # unpicklers that call `cls.__new__` (tblib's, as Dask's) find first.


class ParseError(TunnelscanError):
    """A text input (CSV, profile, LandXML, IFC, TOML, OBJ, PCD, ...) is
    malformed; the message names the file and, when known, the line."""


class InvalidParameterError(TunnelscanError):
    """A parameter, or an input array's shape, is out of its valid range;
    the message names the parameter, its value and the rule it breaks."""


class StationOutOfRangeError(TunnelscanError):
    """A station lies outside the alignment; the message gives the valid
    range."""


class OutsideAlignmentError(TunnelscanError):
    """A point has no foot on the centreline within the alignment's
    stations."""


class DegenerateError(TunnelscanError):
    """The input geometry is degenerate for the operation (too few points,
    collinear pairs, ...)."""


class NoConvergenceError(TunnelscanError):
    """An iterative solver did not converge; the message names it and its
    iteration cap."""


class LasError(TunnelscanError):
    """The LAS/LAZ library refused a file; the message names the file."""
