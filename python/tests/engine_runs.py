"""The engine binary the tests drive (`SPMHD_ENGINE`, default the release
build of this checkout) and the small runs they record with it."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import spmhd

ENGINE = os.environ.get(
    "SPMHD_ENGINE", str(Path(__file__).resolve().parents[2] / "target" / "release" / "engine")
)


def engine_or_skip():
    if not os.access(ENGINE, os.X_OK):
        pytest.skip(f"no engine binary at {ENGINE} (set SPMHD_ENGINE)")
    return ENGINE


def record(out_dir, problem, *settings, threads=2, outputs=1):
    """Runs `problem` with `Section.Key=VALUE` settings into `out_dir`; its Run."""
    args = [
        engine_or_skip(),
        "--problem",
        problem,
        "--quiet",
        "--threads",
        str(threads),
        "--set",
        f"IO.OutDir={out_dir}",
        "--set",
        f"IO.OutputFileNumber={outputs}",
    ]
    for s in settings:
        args += ["--set", s]
    subprocess.run(args, check=True)
    return spmhd.open(Path(out_dir) / f"{problem}.mcap")


def export(run, out, grid, fields="rho"):
    """`engine export` of the run's last frame: the .npz's arrays."""
    subprocess.run(
        [engine_or_skip(), "export", run.path, "--grid", str(grid), "--fields", fields, "--out", str(out)],
        check=True,
        capture_output=True,
    )
    return np.load(out)
