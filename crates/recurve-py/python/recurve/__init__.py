"""recurve: robust reconstruction of 2D curves from scattered noisy points.

Python bindings of the Rust library (Wang et al., *Robust reconstruction of 2D curves from
scattered noisy point data*, Computer-Aided Design 50, 2014)::

    import numpy as np
    import recurve

    case = recurve.synth("star", n=3000, noise=0.005, seed=3)
    curves = recurve.reconstruct(case.points)          # (N, 2) float array in
    for c in curves:                                   # list of Curve out
        print(c.closed, c.points.shape)
    print(curves.params["depth"], curves.stats["seconds"]["total"])
    print(recurve.evaluate(curves, case.truth)["hausdorff"])

The reconstruction runs with the GIL released, so threads reconstruct in parallel;
:mod:`recurve.dask` maps batches of slices over a Dask cluster.
"""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, NamedTuple, Optional, Sequence, Union

import numpy as np

from . import _recurve
from ._recurve import RecurveError

__all__ = [
    "Curve",
    "Curves",
    "RecurveError",
    "SynthCase",
    "DEFAULT_XI",
    "DEFAULT_ITERATIONS",
    "reconstruct",
    "read_points",
    "evaluate",
    "synth",
    "as_points",
]

#: ξ: skeleton branches shorter than this many cells are pruned (the CLI's ``--xi`` default).
DEFAULT_XI: float = _recurve.DEFAULT_XI
#: n: bilateral normal-filter passes (the CLI's ``--iterations`` default).
DEFAULT_ITERATIONS: int = _recurve.DEFAULT_ITERATIONS

_NATIVE = (np.dtype(np.float64), np.dtype(np.float32))


def as_points(points: Any, name: str = "points") -> np.ndarray:
    """Checks ``points`` and returns it as an ``(N, 2)`` float array.

    A float64 or float32 array (any memory order, any strides) is returned as it is — the
    native code reads it in place. Other real dtypes (float16, longdouble, integers, non-native
    byte order) and nested sequences are converted to float64. Raises ``TypeError`` for
    non-numeric, complex or boolean data and ``ValueError`` for a shape other than ``(N, 2)``.
    """
    arr = points if isinstance(points, np.ndarray) else np.asarray(points)
    if arr.dtype.kind not in "fiu":
        raise TypeError(
            f"{name} must be an array of real numbers, got dtype {arr.dtype}"
        )
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {arr.shape}")
    if arr.dtype not in _NATIVE:
        arr = arr.astype(np.float64)
    return arr


class Curve:
    """One reconstructed curve: ``points`` is an ``(M, 2)`` float64 array, ``closed`` says
    whether the last point connects back to the first (which is then not repeated)."""

    __slots__ = ("points", "closed")

    def __init__(self, points: Any, closed: bool = False) -> None:
        pts = as_points(points)
        self.points: np.ndarray = pts.astype(np.float64, copy=False)
        self.closed: bool = bool(closed)

    def __len__(self) -> int:
        return len(self.points)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Curve):
            return NotImplemented
        return self.closed == other.closed and np.array_equal(self.points, other.points)

    __hash__ = None  # type: ignore[assignment]  # mutable, compared by value

    def __repr__(self) -> str:
        kind = "closed" if self.closed else "open"
        return f"Curve({kind}, {len(self.points)} points)"

    def __getstate__(self) -> tuple:
        return (self.points, self.closed)

    def __setstate__(self, state: tuple) -> None:
        self.points, self.closed = state

    def length(self) -> float:
        """Total length of the edges (the closing edge included for a closed curve)."""
        pts = self.points
        if len(pts) < 2:
            return 0.0
        if self.closed:
            pts = np.vstack([pts, pts[:1]])
        return float(np.hypot(*np.diff(pts, axis=0).T).sum())

    def coordinates(self) -> list:
        """The vertices as ``[[x, y], ...]``, the first repeated at the end when closed (the
        GeoJSON and shapely convention)."""
        coords = self.points.tolist()
        if self.closed and coords:
            coords.append(coords[0])
        return coords

    def to_geojson(self) -> dict:
        """A GeoJSON ``Feature`` with a ``LineString`` geometry (closed curves end on their first
        point) and the property ``closed``."""
        return {
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": self.coordinates()},
            "properties": {"closed": self.closed},
        }

    def to_shapely(self) -> Any:
        """A ``shapely.LinearRing`` (closed, 3 points or more) or ``shapely.LineString``.

        Needs shapely (``pip install shapely``); raises ``ImportError`` naming it otherwise.
        """
        try:
            import shapely
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Curve.to_shapely needs shapely: pip install shapely") from e
        if self.closed and len(self.points) >= 3:
            return shapely.LinearRing(self.points)
        return shapely.LineString(self.points)


class Curves(list):
    """The result of :func:`reconstruct`: a ``list`` of :class:`Curve` with

    * ``params``: the parameters actually used (``depth``, ``tau``, ``xi``, ``iterations``,
      the derived ``min_points``, ``cell_size``, ..., and ``all``: every parameter as given);
    * ``stats``: counts (``input_points``, ``segments_kept``, ``outlier_points``, ...,
      ``curves``) and ``seconds``, the wall time of each stage;
    * ``explanation``: the estimates made from the data (``params["estimates"]``: spacing,
      gaps, background, noise width) and the parameters chosen from them, in words (what
      ``recurve reconstruct --explain`` prints).

    ``params`` and ``stats`` are those of ``recurve reconstruct``'s JSON output.
    """

    def __init__(
        self,
        curves: Iterable[Curve] = (),
        params: Optional[dict] = None,
        stats: Optional[dict] = None,
        explanation: str = "",
    ) -> None:
        super().__init__(curves)
        self.params: dict = params if params is not None else {}
        self.stats: dict = stats if stats is not None else {}
        self.explanation: str = explanation

    def __repr__(self) -> str:
        return f"Curves({list.__repr__(self)})"

    def to_geojson(self) -> dict:
        """A GeoJSON ``FeatureCollection`` of the curves (see :meth:`Curve.to_geojson`)."""
        return {
            "type": "FeatureCollection",
            "features": [c.to_geojson() for c in self],
        }

    def to_json(self) -> dict:
        """The document of ``recurve reconstruct``: ``{"curves": [{"closed", "points"}],
        "params": ..., "stats": ...}``."""
        return {
            "curves": [{"closed": c.closed, "points": c.points.tolist()} for c in self],
            "params": self.params,
            "stats": self.stats,
        }


def reconstruct(
    points: Any,
    *,
    depth: Optional[int] = None,
    tau: Optional[float] = None,
    xi: float = DEFAULT_XI,
    iterations: int = DEFAULT_ITERATIONS,
    corners: bool = True,
    end_extension: bool = True,
    ring: bool = True,
    polish: bool = True,
    finer: bool = True,
    ridge_split: bool = True,
    junction_check: bool = True,
    finer_solid: bool = True,
) -> Curves:
    """Reconstructs curves from scattered points (the CLI's ``recurve reconstruct``).

    ``points`` is an ``(N, 2)`` array (see :func:`as_points` for the dtypes accepted; float64
    and float32 arrays are not copied by numpy). The parameters have the CLI's names and
    defaults; ``None`` means derived from the data:

    * ``depth`` (``--depth``): d, grid cells per side of the unit box;
    * ``tau`` (``--tau``): τ, segments with fewer cells are outliers;
    * ``xi`` (``--xi``): ξ, skeleton branches shorter than this many cells are pruned;
    * ``iterations`` (``--iterations``): n, bilateral normal-filter passes;
    * ``corners=False`` (``--no-corners``): skip corner restoration;
    * ``end_extension=False`` (``--no-end-extension``): skip open-end extension;
    * ``ring=False`` (``--no-ring``): skip the ring model (Stage 13), keep the grid pipeline's
      curves;
    * ``polish=False`` (``--no-polish``): skip the polish (Stage 10f), keep the vertices where
      the refit and the feature filter put them;
    * ``finer=False`` (``--no-finer``): skip the finer-grid check (Stage 14), keep the
      density scan's d;
    * ``ridge_split=False`` (``--no-ridge-split``): skip the ridge split (Stage 2c), keep the
      first pass's band where the noise spans a cell or more;
    * ``junction_check=False`` (``--no-junction-check``): skip the junction check (Stage
      14b), keep the density scan's d among outliers where ends of open curves lie on other
      curves;
    * ``finer_solid=False`` (``--no-finer-solid``): skip the finer candidate's run (Stage
      14a), keep the density scan's d where a finer scale's pin-holes are within sampling
      error of the bound.

    The GIL is released while the pipeline runs. Raises :class:`RecurveError` (a
    ``ValueError``) with the library's message for unusable input or parameters (too few
    points, a non-finite coordinate, a grid too large, ...).
    """
    arr = as_points(points)
    for name, value in (("depth", depth), ("iterations", iterations)):
        if value is not None and int(value) < 0:
            raise RecurveError(f"invalid parameter {name}: must not be negative, got {value}")
    raw, params, stats, explanation = _recurve.reconstruct(
        arr,
        None if depth is None else int(depth),
        None if tau is None else float(tau),
        float(xi),
        int(iterations),
        bool(corners),
        bool(end_extension),
        bool(ring),
        bool(polish),
        bool(finer),
        bool(ridge_split),
        bool(junction_check),
        bool(finer_solid),
    )
    return Curves(
        (_curve(p, c) for p, c in raw), json.loads(params), json.loads(stats), explanation
    )


def _curve(points: np.ndarray, closed: bool) -> Curve:
    # Arrays made by the native code are already (M, 2) float64: skip the checks.
    c = Curve.__new__(Curve)
    c.points, c.closed = points, closed
    return c


def read_points(path: Union[str, os.PathLike]) -> np.ndarray:
    """Reads a point file in the CLI's text format (one ``x y`` per line; spaces, tabs or one
    comma; ``#`` comments) into an ``(N, 2)`` float64 array.

    Raises ``OSError`` (``FileNotFoundError``, ...) when the file cannot be read and
    :class:`RecurveError` naming the file and line for a malformed line.
    """
    return _recurve.read_points(os.fspath(path))


CurvesLike = Union[Curves, Sequence[Curve], Sequence[Any]]
TruthLike = Union[str, os.PathLike, dict, CurvesLike]


def _pairs(curves: Iterable[Any], name: str) -> list:
    out = []
    for k, c in enumerate(curves):
        if isinstance(c, Curve):
            out.append((c.points, c.closed))
        elif isinstance(c, tuple) and len(c) == 2:
            out.append((as_points(c[0], f"{name}[{k}] points"), bool(c[1])))
        else:
            out.append((as_points(c, f"{name}[{k}]"), False))
    return out


def _read_json_text(source: Union[str, os.PathLike, dict]) -> str:
    if isinstance(source, dict):
        return json.dumps(source)
    with open(os.fspath(source), encoding="utf-8") as f:
        return f.read()


def evaluate(
    curves: CurvesLike,
    truth: Optional[TruthLike] = None,
    *,
    corners: Any = None,
    points: Any = None,
    meta: Union[str, os.PathLike, dict, None] = None,
) -> dict:
    """Scores a reconstruction with the library's metrics (``recurve eval --json``; the
    reference scorer ``score.py`` reproduced to rounding).

    * ``curves``: the reconstruction — :class:`Curve` objects, ``(points, closed)`` pairs or
      bare ``(M, 2)`` arrays (open curves);
    * ``truth``: the path of a ``truth.json``, its parsed JSON (a dict with ``"curves"`` and
      optionally ``"corners"``), or a list of curves as above; ``None`` scores without truth;
    * ``corners``: the truth's sharp corners, ``(K, 2)`` (replacing those of a ``truth.json``);
    * ``points``: the input points, for the fidelity and coverage figures;
    * ``meta``: a case's ``meta.json`` (path or dict), for the inlier estimate.

    Returns a dict of every metric (``hausdorff``, ``mean_dist``, ``topology_ok``,
    ``corner_recall``, ...; lengths as fractions of ``diag``). Raises :class:`RecurveError`
    for an empty reconstruction or a malformed truth.
    """
    rec = _pairs(curves, "curves")
    truth_json = None
    if isinstance(truth, (str, os.PathLike, dict)):
        truth_json = _read_json_text(truth)
    elif truth is not None:
        truth_json = json.dumps(
            {
                "curves": [
                    {"closed": closed, "points": pts.tolist()}
                    for pts, closed in _pairs(truth, "truth")
                ]
            }
        )
    if corners is not None:
        if truth_json is None:
            raise ValueError("corners are scored against a truth: pass truth too")
        doc = json.loads(truth_json)
        if not isinstance(doc, dict):
            doc = {"curves": doc}
        doc["corners"] = np.asarray(as_points(corners, "corners"), dtype=np.float64).tolist()
        truth_json = json.dumps(doc)
    pts = None if points is None else as_points(points)
    meta_json = None if meta is None else _read_json_text(meta)
    return json.loads(_recurve.evaluate(rec, truth_json, pts, meta_json))


class SynthCase(NamedTuple):
    """A synthetic case: ``points`` (noisy samples and outliers, shuffled, ``(N, 2)``),
    ``truth`` (the true curves) and ``corners`` (the truth's sharp corners, ``(K, 2)``)."""

    points: np.ndarray
    truth: Curves
    corners: np.ndarray


def synth(
    shape: str,
    *,
    n: int = 3000,
    noise: float = 0.01,
    outliers: int = 0,
    nonuniform: bool = False,
    seed: int = 1,
) -> SynthCase:
    """Generates a synthetic case with the library's generator (``recurve synth``).

    ``shape`` is a built-in shape (ellipse, rectangle, star, gear, spiral, sine, concentric,
    crossing); ``n`` curve samples with Gaussian ``noise`` (σ as a fraction of the truth's
    bounding-box diagonal), ``outliers`` uniform outliers on top, ``nonuniform`` sampling
    density varying 10x, ``seed`` for the generator (same arguments, same case).
    """
    pts, truth, corners = _recurve.synth(
        str(shape), int(n), float(noise), int(outliers), bool(nonuniform), int(seed)
    )
    return SynthCase(pts, Curves(_curve(p, c) for p, c in truth), corners)
