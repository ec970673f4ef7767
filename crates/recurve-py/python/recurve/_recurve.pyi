"""Type hints of the native module ``recurve._recurve`` (pyo3); use the wrappers in
``recurve`` instead, which check their arguments and document them."""

from typing import Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

class RecurveError(ValueError):
    """An error of the recurve library (bad input or parameters)."""

DEFAULT_XI: float
DEFAULT_ITERATIONS: int

_Pairs = list[Tuple[npt.NDArray[np.float64], bool]]

def reconstruct(
    points: npt.NDArray[np.floating],
    depth: Optional[int],
    tau: Optional[float],
    xi: float,
    iterations: int,
    corners: bool,
    end_extension: bool,
    ring: bool,
    polish: bool,
    finer: bool,
    ridge_split: bool,
    junction_check: bool,
    finer_solid: bool,
) -> Tuple[_Pairs, str, str, str]: ...
def read_points(path: str) -> npt.NDArray[np.float64]: ...
def evaluate(
    curves: Sequence[Tuple[npt.NDArray[np.floating], bool]],
    truth_json: Optional[str],
    points: Optional[npt.NDArray[np.floating]],
    meta_json: Optional[str],
) -> str: ...
def synth(
    shape: str, n: int, noise: float, outliers: int, nonuniform: bool, seed: int
) -> Tuple[npt.NDArray[np.float64], _Pairs, npt.NDArray[np.float64]]: ...
