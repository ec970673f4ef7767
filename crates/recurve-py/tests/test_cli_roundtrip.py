"""The Python API gives exactly what the CLI gives: curves, parameters, counts, metrics."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import recurve
from conftest import BUNDLED_CASES, SHARED_DATA

# Shared cases with outliers, open curves, several curves, non-uniform sampling, corners.
SHARED = [
    "bunny-slice-h62",
    "crossing_n2_o50",
    "ellipse_n2_o0_nu",
    "gear12_n1_o0",
    "glyph-dejavusans-8_n1_o50",
    "hershey-futural-A_n0.5_o0_nu",
]
BUNDLED = sorted(p.name for p in BUNDLED_CASES.iterdir() if (p / "points.xy").exists())


def case_dir(name):
    if name in BUNDLED:
        return BUNDLED_CASES / name
    d = SHARED_DATA / name
    if not (d / "points.xy").exists():
        pytest.skip(f"shared case {name} not found under {SHARED_DATA}")
    return d


def run_cli(cli, *args):
    out = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out


def without_times(stats):
    return {k: v for k, v in stats.items() if k != "seconds"}


def assert_same(doc, curves):
    assert len(curves) == len(doc["curves"])
    for c, d in zip(curves, doc["curves"]):
        assert c.closed == d["closed"]
        # serde_json writes shortest round-trip decimals: equality is exact
        assert np.array_equal(c.points, np.array(d["points"], dtype=np.float64).reshape(-1, 2))
    assert curves.params == doc["params"]
    assert without_times(curves.stats) == without_times(doc["stats"])


def test_bundled_cases_are_found():
    assert len(BUNDLED) >= 8


@pytest.mark.parametrize("name", BUNDLED + SHARED)
def test_same_curves_as_the_cli(cli, tmp_path, name):
    d = case_dir(name)
    out = tmp_path / "rec.json"
    run_cli(cli, "reconstruct", d / "points.xy", "-o", out)
    doc = json.loads(out.read_text())
    curves = recurve.reconstruct(recurve.read_points(d / "points.xy"))
    assert_same(doc, curves)
    if (d / "truth.json").exists():
        cli_report = json.loads(
            run_cli(cli, "eval", out, "--truth", d / "truth.json", "--points", d / "points.xy",
                    "--meta", d / "meta.json", "--json").stdout
        )
        report = recurve.evaluate(curves, d / "truth.json",
                                  points=recurve.read_points(d / "points.xy"), meta=d / "meta.json")
        # The CLI reads the curves back from its JSON file. serde_json writes shortest
        # round-trip decimals and, with its `float_roundtrip` feature, parses them back
        # exactly, so the figures are equal, not merely close: a near-zero corner angle
        # (an arccos of a cosine near 1) turns one unit in the last place of a coordinate
        # into 1e-6 degrees, which is why the default parser is not enough.
        assert_same_report(report, cli_report)


def assert_same_report(a, b, where="report"):
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for k in a:
            assert_same_report(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same_report(x, y, f"{where}[{k}]")
    else:
        assert a == b, where


def test_explicit_parameters_mean_the_same_as_the_cli_flags(cli, tmp_path):
    d = BUNDLED_CASES / "glyph-dejavusans-R_n1_o0"
    out = tmp_path / "rec.json"
    run_cli(cli, "reconstruct", d / "points.xy", "-o", out, "--depth", 70, "--tau", 5, "--xi", 3.5,
            "--iterations", 4, "--no-corners", "--no-end-extension")
    curves = recurve.reconstruct(recurve.read_points(d / "points.xy"), depth=70, tau=5, xi=3.5,
                                 iterations=4, corners=False, end_extension=False)
    assert_same(json.loads(out.read_text()), curves)
    assert curves.params["depth"] == 70


def test_to_json_is_the_cli_document(cli, tmp_path):
    d = BUNDLED_CASES / "star5_n0.5_o0"
    out = tmp_path / "rec.json"
    run_cli(cli, "reconstruct", d / "points.xy", "-o", out)
    doc = recurve.reconstruct(recurve.read_points(d / "points.xy")).to_json()
    cli_doc = json.loads(out.read_text())
    assert doc["curves"] == cli_doc["curves"]
    assert doc["params"] == cli_doc["params"]
