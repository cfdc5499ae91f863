from .errors import DegenerateError as DegenerateError, InvalidParameterError as InvalidParameterError, IoError as IoError
from .errors import LasError as LasError, NoConvergenceError as NoConvergenceError, OutsideAlignmentError as OutsideAlignmentError
from .errors import ParseError as ParseError, StationOutOfRangeError as StationOutOfRangeError, TunnelscanError as TunnelscanError
from ._tunnelscan import Alignment as Alignment, Profile as Profile, LABEL_NONE as LABEL_NONE, axis as axis, deviation as deviation
from ._tunnelscan import merge_deviation_summaries as merge_deviation_summaries, register as register, ring_labels as ring_labels
from ._tunnelscan import rings as rings, scan_pass as scan_pass, sections as sections, sweep as sweep
