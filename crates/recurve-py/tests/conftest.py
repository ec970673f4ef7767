"""Shared fixtures: the repository's paths, the CLI binary, the benchmark cases."""

from __future__ import annotations

import os
import pathlib

import pytest

# The library runs its stages on a thread pool sized to the machine (rayon). The tests measure
# what the binding does (the GIL released, threads of Python running in parallel), so each call
# gets one thread; this must be set before the first call in the process.
os.environ.setdefault("RAYON_NUM_THREADS", "1")

REPO = pathlib.Path(__file__).resolve().parents[3]
#: Cases bundled with the repository (copies of a few shared cases, with truth).
BUNDLED_CASES = REPO / "crates" / "recurve" / "tests" / "data" / "cases"
#: The shared benchmark, beside the repository (absent on some machines: tests then skip).
SHARED_DATA = pathlib.Path(
    os.environ.get("RECURVE_SHARED_DATA", REPO.parent / "shared" / "data")
)


def cli_path() -> pathlib.Path | None:
    """The `recurve` binary: $RECURVE_CLI (scripts/test sets it), else target/release."""
    env = os.environ.get("RECURVE_CLI")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = target / "release" / "recurve"
    return exe if exe.exists() else None


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    exe = cli_path()
    if exe is None:
        pytest.skip("the recurve binary is not built (cargo build --release -p recurve-cli)")
    assert exe.exists(), f"RECURVE_CLI={exe} does not exist"
    return exe
