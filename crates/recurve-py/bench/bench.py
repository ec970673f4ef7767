#!/usr/bin/env python3
"""Benchmarks of the Python package (the figures of issue 8), printed as markdown tables.

    python crates/recurve-py/bench/bench.py overhead [--points 100000] [--repeat 5]
    python crates/recurve-py/bench/bench.py dask [--slices 1000] [--points 20000]

``overhead``: the wall time of ``recurve.reconstruct`` on an (N, 2) array against the Rust
pipeline's own timer for the same call (``stats["seconds"]["total"]``, `Pipeline::run` from
start to end) and against ``recurve bench speed-one`` (the Rust API in its own process, on the
same points written to a file); medians over ``--repeat`` runs.

``dask``: ``--slices`` synthetic slices of ``--points`` points, reconstructed by
``recurve.dask.reconstruct_slices`` on a LocalCluster of 2 worker processes with one thread
each, against the same loop (``recurve.dask.reconstruct_batch``) in this process on one thread.
The cluster's start-up is timed apart; the Dask time includes sending the arrays to the workers
and gathering the curves. The CPU columns (this process's CPU time for the loop, the busiest
worker's for the Dask run) tell what the run would take with a core each when the machine is
shared.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import recurve

REPO = pathlib.Path(__file__).resolve().parents[3]


def overhead(args: argparse.Namespace) -> None:
    case = recurve.synth("gear", n=args.points, noise=0.005, seed=7)
    pts = case.points
    walls, inner, rust = [], [], []
    cli = pathlib.Path(args.cli)
    with tempfile.TemporaryDirectory() as d:
        f = pathlib.Path(d) / "points.xy"
        f.write_text("".join(f"{x!r} {y!r}\n" for x, y in pts.tolist()))
        # Interleaved, so that both sides see the same load on the machine.
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            rec = recurve.reconstruct(pts)
            walls.append(time.perf_counter() - t0)
            inner.append(rec.stats["seconds"]["total"])
            if cli.exists():
                out = subprocess.run([str(cli), "bench", "speed-one", str(f)], check=True,
                                     capture_output=True, text=True)
                rust.append(json.loads(out.stdout)["stages"]["total"])
    print("| points | statistic | Python `recurve.reconstruct` (s) | Rust `Pipeline::run`, same "
          "call (s) | Rust API, own process (s) | overhead vs same call | vs own process |")
    print("|---|---|---|---|---|---|---|")
    for name, stat in (("median", statistics.median), ("min", min)):
        w, i = stat(walls), stat(inner)
        r = stat(rust) if rust else float("nan")
        print(f"| {len(pts)} | {name} | {w:.4f} | {i:.4f} | {r:.4f} | {100 * (w - i) / i:+.2f} % "
              f"| {100 * (w - r) / r:+.2f} % |")
    print(f"\n{args.repeat} runs each, interleaved; {len(rec)} curves, d = {rec.params['depth']}.")


def dask(args: argparse.Namespace) -> None:
    from distributed import Client, LocalCluster

    import recurve.dask as rd

    shapes = ["ellipse", "rectangle", "star", "gear", "concentric", "crossing"]
    t0 = time.perf_counter()
    slices = {
        f"slice-{k:05d}": recurve.synth(shapes[k % len(shapes)], n=args.points, noise=0.005,
                                        seed=k).points
        for k in range(args.slices)
    }
    gen = time.perf_counter() - t0

    t0, c0 = time.perf_counter(), time.process_time()
    serial = rd.reconstruct_batch(list(slices.items()))
    one, one_cpu = time.perf_counter() - t0, time.process_time() - c0

    t0 = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, worker_dashboard_address=None,
                      silence_logs=40) as cluster, Client(cluster) as client:
        client.wait_for_workers(2)
        startup = time.perf_counter() - t0
        cpu0 = client.run(time.process_time)
        t0 = time.perf_counter()
        got = rd.reconstruct_slices(client, slices)
        two = time.perf_counter() - t0
        cpu1 = client.run(time.process_time)
    # CPU seconds of the busiest worker: the wall time the run would take with a core each
    busiest = max(cpu1[w] - cpu0[w] for w in cpu1)
    same = all(list(a.curves) == list(b.curves) for a, b in zip(got, serial))
    batch = rd.batch_size_for(len(slices), 2)
    print("| slices × points | one process, one thread (s) | Dask, 2 workers × 1 thread (s) "
          "| speed-up | CPU s: serial / busiest worker | CPU speed-up | slices per task "
          "| cluster start-up (s) | same curves |")
    print("|---|---|---|---|---|---|---|---|---|")
    print(f"| {args.slices} × {args.points} | {one:.1f} | {two:.1f} | {one / two:.2f}x "
          f"| {one_cpu:.1f} / {busiest:.1f} | {one_cpu / busiest:.2f}x | {batch} "
          f"| {startup:.1f} | {'yes' if same else 'NO'} |")
    load = " / ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"\n(generating the slices took {gen:.1f} s, not counted; {os.cpu_count()} cores; load "
          f"average at the end {load} over 1 / 5 / 15 min: anything above 1 means other work "
          "shared the cores)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    o = sub.add_parser("overhead", help="Python call vs the Rust API")
    o.add_argument("--points", type=int, default=100_000)
    o.add_argument("--repeat", type=int, default=5)
    o.add_argument("--cli", default=str(REPO / "target" / "release" / "recurve"))
    d = sub.add_parser("dask", help="Dask LocalCluster vs a one-process loop")
    d.add_argument("--slices", type=int, default=1000)
    d.add_argument("--points", type=int, default=20_000)
    args = ap.parse_args()
    {"overhead": overhead, "dask": dask}[args.what](args)


if __name__ == "__main__":
    main()
