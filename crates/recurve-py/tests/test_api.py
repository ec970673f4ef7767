"""The Python API: reconstruct, read_points, evaluate, synth, conversions, errors."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import recurve
from conftest import BUNDLED_CASES

R = BUNDLED_CASES / "glyph-dejavusans-R_n1_o0"


@pytest.fixture(scope="module")
def star():
    return recurve.synth("star", n=3000, noise=0.005, seed=3)


def test_reconstructs_a_star_close_to_its_truth(star):
    curves = recurve.reconstruct(star.points)
    assert isinstance(curves, recurve.Curves)
    assert len(curves) == 1 and curves[0].closed
    c = curves[0]
    assert c.points.dtype == np.float64 and c.points.ndim == 2 and c.points.shape[1] == 2
    report = recurve.evaluate(curves, star.truth)
    assert report["topology_ok"] is True
    assert report["hausdorff"] < 0.02
    assert report["n_corners"] == 0
    with_corners = recurve.evaluate(curves, star.truth, corners=star.corners)
    assert with_corners["n_corners"] == 10
    assert with_corners["corner_recall"] > 0.5


def test_params_and_stats_are_on_the_result(star):
    curves = recurve.reconstruct(star.points, depth=90, tau=6, xi=4, iterations=3)
    p, s = curves.params, curves.stats
    assert (p["depth"], p["tau"], p["xi"], p["iterations"]) == (90, 6.0, 4.0, 3)
    assert p["depth_auto"] is False
    assert s["input_points"] == len(star.points)
    assert s["curves"] == len(curves)
    assert s["seconds"]["total"] > 0
    auto = recurve.reconstruct(star.points)
    assert auto.params["depth_auto"] is True
    assert auto.params["xi"] == recurve.DEFAULT_XI
    assert auto.params["iterations"] == recurve.DEFAULT_ITERATIONS
    # The estimates and their explanation (`--explain`) come with the result.
    assert auto.params["depth_rule"] == "finest_stable"
    assert auto.params["estimates"]["spacing"] > 0
    assert f"d = {auto.params['depth']} cells per side" in auto.explanation
    assert "as given" in curves.explanation


def test_corner_and_end_switches_reach_the_library(star):
    on = recurve.reconstruct(star.points)
    off = recurve.reconstruct(star.points, corners=False, end_extension=False)
    assert on.params["all"]["corners"]["restore_corners"] is True
    assert off.params["all"]["corners"]["restore_corners"] is False
    assert off.params["all"]["corners"]["extend_ends"] is False
    assert on.stats["corners_restored"] > 0
    assert off.stats["corners_restored"] == 0


def test_the_ring_switch_reaches_the_library():
    # 12 % noise fills the ellipse: the ring model (Stage 13) replaces the grid's curves.
    blob = recurve.synth("ellipse", n=2000, noise=0.12, seed=2)
    on = recurve.reconstruct(blob.points)
    off = recurve.reconstruct(blob.points, ring=False)
    assert on.params["all"]["ring"]["enabled"] is True
    assert off.params["all"]["ring"]["enabled"] is False
    assert on.stats["ring"]["choice"] == "ring" and off.stats["ring"] is None
    assert len(on) == 1 and on[0].closed
    assert "ring model" in on.explanation
    assert recurve.evaluate(on, blob.truth)["hausdorff"] < recurve.evaluate(off, blob.truth)["hausdorff"]


def test_the_polish_switch_reaches_the_library():
    # 1 % noise on a smooth closed curve: the polish (Stage 10f) averages over windows many
    # noise widths long and halves the wiggle the grid-sized windows leave.
    blob = recurve.synth("ellipse", n=3000, noise=0.01, seed=3)
    on = recurve.reconstruct(blob.points)
    off = recurve.reconstruct(blob.points, polish=False)
    assert on.params["all"]["polish"]["enabled"] is True
    assert off.params["all"]["polish"]["enabled"] is False
    assert on.stats["polish"]["moves"] > 0 and off.stats["polish"] is None
    assert "polish:" in on.explanation
    assert recurve.evaluate(on, blob.truth)["hausdorff"] < recurve.evaluate(off, blob.truth)["hausdorff"]


def test_the_finer_grid_switch_reaches_the_library():
    # A serif S whose density varies 10x: the density scan's d fills its serifs in, and Stage
    # 14 keeps a finer grid's result.
    case = BUNDLED_CASES / "glyph-dejavuserif-S_n1_o0_nu"
    pts = recurve.read_points(case / "points.xy")
    on = recurve.reconstruct(pts)
    off = recurve.reconstruct(pts, finer=False)
    assert on.params["all"]["resolution"]["enabled"] is True
    assert off.params["all"]["resolution"]["enabled"] is False
    assert on.params["depth"] > off.params["depth"]
    assert on.stats["resolution"]["chosen"] == on.params["depth"]
    assert "finer grids (Stage 14)" in on.explanation
    truth = case / "truth.json"
    assert recurve.evaluate(on, truth)["hausdorff"] < recurve.evaluate(off, truth)["hausdorff"]


def test_the_ridge_split_switch_reaches_the_library():
    # At 5 % noise the noise spans a cell or more: Stage 2c splits the band, and its check
    # scores the split against a run without it; switched off, neither runs.
    blob = recurve.synth("ellipse", n=3000, noise=0.05, seed=5)
    on = recurve.reconstruct(blob.points)
    off = recurve.reconstruct(blob.points, ridge_split=False)
    assert on.params["all"]["ridge"]["enabled"] is True
    assert off.params["all"]["ridge"]["enabled"] is False
    check = on.stats["ridge_check"]
    assert check is not None and check["split"]["cells"] > 0
    assert (on.stats["ridge"] is not None) == check["kept_split"]
    assert "ridge split" in on.explanation
    assert off.stats["ridge"] is None and off.stats["ridge_check"] is None


def test_the_finer_solid_switch_reaches_the_library():
    # A 5 %-noise ellipse: one scale finer than the density scan's choice the band's
    # pin-holes are within sampling error of the 1 % bound; Stage 14a runs the pipeline
    # there and keeps the run (the same one closed curve); switched off, it does not run.
    blob = recurve.synth("ellipse", n=3000, noise=0.05, seed=2)
    on = recurve.reconstruct(blob.points)
    off = recurve.reconstruct(blob.points, finer_solid=False)
    assert on.params["all"]["resolution"]["finer_solid"] is True
    assert off.params["all"]["resolution"]["finer_solid"] is False
    check = on.stats["finer_solid"]
    assert check is not None and check["depth"] > check["first_depth"]
    assert check["kept"] is True and on.params["depth"] == check["depth"]
    assert off.stats["finer_solid"] is None and off.params["depth"] == check["first_depth"]
    assert "finer candidate (Stage 14a)" in on.explanation


def test_the_junction_check_switch_reaches_the_library():
    # A DejaVu 8 among 50 % outliers: the density scan's grid merges its waist (ends of open
    # curves lying on other curves), and Stage 14b keeps a finer grid's result, which parts
    # the outline and the counters.
    case = BUNDLED_CASES / "glyph-dejavusans-8_n1_o50"
    pts = recurve.read_points(case / "points.xy")
    on = recurve.reconstruct(pts)
    off = recurve.reconstruct(pts, junction_check=False)
    assert on.params["all"]["junction"]["enabled"] is True
    assert off.params["all"]["junction"]["enabled"] is False
    assert on.params["depth"] > off.params["depth"]
    check = on.stats["junction"]
    assert check["first"]["attached"] > 0 and check["chosen"] == on.params["depth"]
    assert off.stats["junction"] is None
    assert "junctions (Stage 14b)" in on.explanation
    truth = case / "truth.json"
    assert recurve.evaluate(on, truth)["topology_ok"] is True
    assert recurve.evaluate(off, truth)["topology_ok"] is False


def test_every_float_dtype_and_order_gives_the_same_curves(star):
    ref = recurve.reconstruct(star.points)
    for v in [np.asfortranarray(star.points), star.points.astype(">f8"), star.points.tolist()]:
        assert list(recurve.reconstruct(v)) == list(ref)
    f32 = star.points.astype(np.float32)
    ref32 = recurve.reconstruct(f32)
    assert len(ref32) == 1 and ref32[0].points.dtype == np.float64
    # float32 is widened exactly, in Rust or (for longdouble) by numpy first
    for v in [np.asfortranarray(f32), f32.astype(np.longdouble), f32.astype(np.float64)]:
        assert list(recurve.reconstruct(v)) == list(ref32)
    half = recurve.reconstruct(star.points.astype(np.float16))
    assert half.stats["input_points"] == len(star.points)
    ints = recurve.reconstruct(np.round(star.points * 1000).astype(np.int32))
    assert ints.stats["input_points"] == len(star.points)


def test_float64_and_float32_arrays_are_not_copied(star):
    for a in (star.points, np.asfortranarray(star.points), star.points.astype(np.float32)):
        assert recurve.as_points(a) is a


def test_non_contiguous_views_are_read_through_their_strides(star):
    wide = np.zeros((len(star.points), 5))
    wide[:, 1], wide[:, 3] = star.points[:, 0], star.points[:, 1]
    view = wide[:, 1::2]
    assert not view.flags.c_contiguous and not view.flags.f_contiguous
    assert list(recurve.reconstruct(view)) == list(recurve.reconstruct(star.points))


@pytest.mark.parametrize(
    "bad, error, message",
    [
        (np.zeros((10, 3)), ValueError, r"shape \(N, 2\), got \(10, 3\)"),
        (np.zeros(20), ValueError, r"shape \(N, 2\), got \(20,\)"),
        (np.zeros((2, 10, 2)), ValueError, "shape"),
        (np.zeros((10, 2), dtype=complex), TypeError, "complex128"),
        (np.zeros((10, 2), dtype=bool), TypeError, "bool"),
        (np.array([["a", "b"]]), TypeError, "<U1"),
        ([[0.0, 1.0], [2.0]], ValueError, "inhomogeneous"),
    ],
)
def test_bad_dtypes_and_shapes_are_python_errors(bad, error, message):
    with pytest.raises(error, match=message):
        recurve.reconstruct(bad)


def test_library_errors_arrive_with_the_rust_message():
    with pytest.raises(recurve.RecurveError, match="too few distinct points: found 0"):
        recurve.reconstruct(np.zeros((0, 2)))
    with pytest.raises(recurve.RecurveError, match="too few distinct points: found 1"):
        recurve.reconstruct(np.ones((50, 2)))
    pts = recurve.synth("ellipse", n=500).points.copy()
    pts[17, 1] = np.nan
    with pytest.raises(recurve.RecurveError, match="point 17 has a non-finite coordinate"):
        recurve.reconstruct(pts)
    with pytest.raises(recurve.RecurveError, match="invalid parameter"):
        recurve.reconstruct(recurve.synth("ellipse", n=500).points, xi=-1.0)
    with pytest.raises(recurve.RecurveError, match="exceeds the limit"):
        recurve.reconstruct(recurve.synth("ellipse", n=500).points, depth=10**6)
    with pytest.raises(recurve.RecurveError, match="invalid parameter depth"):
        recurve.reconstruct(recurve.synth("ellipse", n=500).points, depth=-3)
    assert issubclass(recurve.RecurveError, ValueError)


def test_read_points_uses_the_library_reader(tmp_path):
    pts = recurve.read_points(R / "points.xy")
    assert pts.shape == (4000, 2) and pts.dtype == np.float64
    f = tmp_path / "p.xy"
    f.write_text("# comment\n1 2\n\n3,4 extra\n5\t6\n")
    assert recurve.read_points(str(f)).tolist() == [[1, 2], [3, 4], [5, 6]]
    f.write_text("1 2\n3 x\n")
    with pytest.raises(recurve.RecurveError, match=r"p\.xy: line 2: cannot parse y"):
        recurve.read_points(f)
    with pytest.raises(FileNotFoundError, match="missing.xy"):
        recurve.read_points(tmp_path / "missing.xy")
    with pytest.raises(IsADirectoryError):
        recurve.read_points(tmp_path)


def test_evaluate_accepts_paths_dicts_and_curve_lists(star):
    rec = recurve.reconstruct(recurve.read_points(R / "points.xy"))
    by_path = recurve.evaluate(rec, R / "truth.json", points=recurve.read_points(R / "points.xy"),
                               meta=R / "meta.json")
    assert by_path["has_truth"] and by_path["n_corners"] == 9
    assert by_path["fid_median"] is not None
    truth = recurve.evaluate(rec, str(R / "truth.json"))
    as_pairs = recurve.evaluate([(c.points, c.closed) for c in rec], str(R / "truth.json"))
    assert truth == as_pairs
    assert recurve.evaluate(rec, rec)["hausdorff"] < 1e-12
    no_truth = recurve.evaluate(rec, points=recurve.read_points(R / "points.xy"))
    assert no_truth["has_truth"] is False and no_truth["hausdorff"] is None
    with pytest.raises(recurve.RecurveError, match="no curves"):
        recurve.evaluate([], R / "truth.json")
    with pytest.raises(recurve.RecurveError, match="truth: .*'curves'"):
        recurve.evaluate(rec, {"lines": []})


def test_geojson_and_shapely(star):
    curves = recurve.reconstruct(star.points)
    gj = curves.to_geojson()
    assert gj["type"] == "FeatureCollection" and len(gj["features"]) == 1
    f = gj["features"][0]
    coords = f["geometry"]["coordinates"]
    assert f["geometry"]["type"] == "LineString" and f["properties"]["closed"] is True
    assert coords[0] == coords[-1] and len(coords) == len(curves[0]) + 1
    shapely = pytest.importorskip("shapely")
    ring = curves[0].to_shapely()
    assert isinstance(ring, shapely.LinearRing) and ring.is_closed
    assert abs(ring.length - curves[0].length()) < 1e-9 * ring.length
    line = recurve.Curve(star.points[:5], closed=False).to_shapely()
    assert isinstance(line, shapely.LineString) and len(line.coords) == 5


def test_results_pickle_with_params_and_stats(star):
    curves = recurve.reconstruct(star.points)
    back = pickle.loads(pickle.dumps(curves))
    assert isinstance(back, recurve.Curves) and list(back) == list(curves)
    assert back.params == curves.params and back.stats == curves.stats


def test_synth_is_deterministic_and_checks_its_shape():
    a = recurve.synth("rectangle", n=500, outliers=50, seed=4)
    b = recurve.synth("rectangle", n=500, outliers=50, seed=4)
    assert np.array_equal(a.points, b.points) and a.points.shape == (550, 2)
    assert a.corners.shape == (4, 2) and len(a.truth) == 1 and a.truth[0].closed
    with pytest.raises(recurve.RecurveError, match="hexagon"):
        recurve.synth("hexagon")
