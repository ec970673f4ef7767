"""The GIL is released while Rust runs: other Python threads go on, and threads reconstruct in
parallel."""

from __future__ import annotations

import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

import recurve


@pytest.fixture(scope="module")
def slices():
    # Four slices of 40k points: about 0.2 s each on one core, long next to thread start-up.
    return [recurve.synth("gear", n=40_000, noise=0.005, seed=s).points for s in range(4)]


def test_python_threads_run_during_a_reconstruction(slices):
    """With the GIL held, the main thread would stand still for a whole call.

    Nothing here depends on how fast the machine is: the worker repeats the call until half a
    second has passed, and the main thread's longest stall is compared with the shortest call
    (a held GIL would make some stall at least that long)."""
    calls = []

    def work():
        start = time.perf_counter()
        while time.perf_counter() - start < 0.5:
            t0 = time.perf_counter()
            recurve.reconstruct(slices[0])
            calls.append(time.perf_counter() - t0)

    ticks = []
    worker = threading.Thread(target=work)
    t0 = time.perf_counter()
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    longest_stall = max(b - a for a, b in zip([t0] + ticks, ticks + [time.perf_counter()]))
    shortest_call = min(calls)
    assert shortest_call > 0.01, "the input is too small to show anything"
    assert longest_stall < 0.5 * shortest_call, (longest_stall, shortest_call, len(calls))


def test_calls_in_two_threads_overlap(slices):
    """Each call's span on the clock: with the GIL held, spans of two threads never overlap."""
    spans = []

    def timed(points):
        t0 = time.perf_counter()
        recurve.reconstruct(points)
        spans.append((t0, time.perf_counter()))

    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(timed, slices))
    spans.sort()
    overlap = sum(max(0.0, min(a[1], b[1]) - b[0]) for a, b in zip(spans, spans[1:]))
    total = sum(e - s for s, e in spans)
    assert overlap > 0.25 * total, (overlap, total)


def busy_cores(interval=0.5):
    """Cores kept busy by other processes, from two samples of /proc/stat (None elsewhere)."""
    def sample():
        with open("/proc/stat") as f:
            values = [int(v) for v in f.readline().split()[1:]]
        return values[3] + values[4], sum(values)  # idle + iowait, total

    try:
        idle0, total0 = sample()
        time.sleep(interval)
        idle1, total1 = sample()
    except OSError:
        return None
    busy = 1.0 - (idle1 - idle0) / max(1, total1 - total0)
    return busy * (os.cpu_count() or 1)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_two_threads_are_faster_than_one(slices):
    """A conservative bound: best of five tries above 1.3x. A speed-up needs free cores: when
    other processes keep more than half a core busy (a shared machine), the test is skipped
    with the figure, since a wall-clock ratio then measures the neighbours."""
    busy = busy_cores()
    if busy is not None and busy > 0.5:
        pytest.skip(f"other processes keep {busy:.1f} of {os.cpu_count()} cores busy")
    serial = [recurve.reconstruct(s) for s in slices]
    best = 0.0
    for _ in range(5):
        t0 = time.perf_counter()
        for s in slices:
            recurve.reconstruct(s)
        one = time.perf_counter() - t0
        t0 = time.perf_counter()
        with ThreadPoolExecutor(max_workers=2) as pool:
            threaded = list(pool.map(recurve.reconstruct, slices))
        two = time.perf_counter() - t0
        assert [list(c) for c in threaded] == [list(c) for c in serial]
        best = max(best, one / two)
        if best > 1.3:
            break
    assert best > 1.3, f"2 threads only {best:.2f}x faster than 1"
