"""recurve.dask on a LocalCluster: two worker processes on loopback give the serial result."""

from __future__ import annotations

import time

import numpy as np
import pytest

import recurve

distributed = pytest.importorskip("distributed")
import recurve.dask as rd  # noqa: E402  (after the importorskip)

SHAPES = ["ellipse", "rectangle", "star", "sine", "crossing", "concentric"]


def synthetic_slices(count):
    """`count` small slices: the built-in shapes with varying noise, seeds and outliers."""
    out = {}
    for k in range(count):
        case = recurve.synth(SHAPES[k % len(SHAPES)], n=400 + 10 * (k % 7),
                             noise=0.002 * (k % 4), outliers=k % 3 * 20, seed=k)
        out[f"slice-{k:04d}"] = case.points
    return out


def same(a, b):
    assert [r.slice_id for r in a] == [r.slice_id for r in b]
    for x, y in zip(a, b):
        assert x.error == y.error
        if x.curves is None:
            assert y.curves is None
            continue
        assert list(x.curves) == list(y.curves), x.slice_id
        assert x.curves.params == y.curves.params


def test_batch_size_keeps_tasks_large_and_threads_busy():
    assert rd.batch_size_for(1000, 2) == 125
    assert rd.batch_size_for(100_000, 64) == 391
    assert rd.batch_size_for(300, 2) == 75  # four tasks, not three, for two threads
    assert rd.batch_size_for(10, 2) == 5
    assert rd.batch_size_for(10**7, 8) == 1000


def test_local_cluster_equals_serial(tmp_path):
    slices = synthetic_slices(300)
    # a few slices as files, read on the workers, and two that fail
    for k in range(5):
        path = tmp_path / f"file-{k}.xy"
        pts = recurve.synth("star", n=500, seed=100 + k).points
        path.write_text("".join(f"{x!r} {y!r}\n" for x, y in pts.tolist()))
        slices[f"file-{k}"] = str(path)
    slices["missing"] = str(tmp_path / "missing.xy")
    slices["one-point"] = np.zeros((1, 2))
    params = {"xi": 4.0, "iterations": 8}
    serial = rd.reconstruct_batch(list(slices.items()), **params)
    assert sum(r.error is not None for r in serial) == 2

    t0 = time.monotonic()
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None, worker_dashboard_address=None, silence_logs=40,
    ) as cluster, distributed.Client(cluster, timeout="60s") as client:
        got = rd.reconstruct_slices(client, slices, batch_size=50, errors="collect",
                                    timeout=180, **params)
        with pytest.raises(recurve.RecurveError, match=r"2 of 307 slices failed: 'missing'"):
            rd.reconstruct_slices(client, slices, errors="raise", timeout=180, **params)
        workers = client.scheduler_info()["workers"]
        assert len(workers) == 2
        assert all(w["host"] == "127.0.0.1" for w in workers.values())
    assert client.status == "closed"
    assert cluster.status.name == "closed"
    assert time.monotonic() - t0 < 240
    same(got, serial)
    failed = {r.slice_id: r.error for r in got if r.error}
    assert set(failed) == {"missing", "one-point"}
    assert "FileNotFoundError" in failed["missing"]
    assert "too few distinct points" in failed["one-point"]


def test_slices_must_be_pairs():
    with pytest.raises(TypeError, match=r"slices\[0\] is not a \(slice_id"):
        rd._items([np.zeros((3, 2))])
