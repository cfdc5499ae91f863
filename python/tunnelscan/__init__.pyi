from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._tunnelscan import Alignment as Alignment, Profile as Profile, TunnelscanError as TunnelscanError
from ._tunnelscan import LABEL_NONE as LABEL_NONE, axis as axis, deviation as deviation, ring_labels as ring_labels, rings as rings, sweep as sweep

_F64 = npt.NDArray[np.float64]

def register(scan: _F64, bim: _F64, weights: Optional[_F64] = None, scale: bool = False) -> Tuple[_F64, Dict[str, Any]]: ...
def sections(alignment: Alignment, profile: Profile, xyz: _F64, stations: Union[_F64, Sequence[float]], thickness: float = 0.05,
             extent: float = 50.0, plane: str = "normal", band: float = 0.5, sector: float = 10.0) -> List[Dict[str, Any]]: ...
def scan_pass(alignment: Alignment, profile: Profile, path: Union[str, PathLike], range_from: Optional[float] = None,
              range_to: Optional[float] = None, stations: Optional[Sequence[float]] = None, out: Optional[Union[str, PathLike]] = None,
              plane: str = "normal", max_distance: float = 50.0, band: float = 0.5, thickness: float = 0.05, extent: float = 50.0,
              sector: float = 10.0) -> Dict[str, Any]: ...
