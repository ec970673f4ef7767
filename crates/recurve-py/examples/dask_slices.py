#!/usr/bin/env python3
"""Reconstruct many slices on a Dask cluster and gather the curves with their slice ids.

    python crates/recurve-py/examples/dask_slices.py                      # a LocalCluster
    python crates/recurve-py/examples/dask_slices.py tcp://scheduler:8786 # a real cluster

Only the client's address differs between the two. Here the slices are synthetic arrays; on
a real scan they would be paths of point files visible to the workers (a shared file system),
e.g. ``{path.stem: str(path) for path in sorted(pathlib.Path("slices").glob("*.xy"))}``.
"""

import sys

from dask.distributed import Client, LocalCluster

import recurve
import recurve.dask


def main() -> None:
    slices = {
        f"z{z:03d}": recurve.synth("gear", n=20_000, noise=0.005, seed=z).points
        for z in range(200)
    }
    if len(sys.argv) > 1:
        client = Client(sys.argv[1])
        cluster = None
    else:
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None)
        client = Client(cluster)
    try:
        results = recurve.dask.reconstruct_slices(client, slices, errors="collect")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    failed = [r for r in results if r.error]
    curves = sum(len(r.curves) for r in results if r.curves is not None)
    print(f"{len(results)} slices, {curves} curves, {len(failed)} failed")
    for r in failed:
        print(f"  {r.slice_id}: {r.error}")
    first = results[0]
    print(first.slice_id, [(c.closed, c.points.shape) for c in first.curves])


if __name__ == "__main__":  # worker processes import this file: keep the work in main()
    main()
