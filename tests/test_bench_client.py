"""The front-end benchmark runs end to end on its smallest settings: one episode through each
path (in-process, an embedded replica, the raw wire), or two side by side, the same rows all
three ways, and no worker comparison when none is asked for."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("lockstep", [1, 2])
def test_the_smallest_run_plays_the_same_rows_each_way_and_skips_the_worker_comparison(lockstep):
    command = [sys.executable, "-m", "benchmarks", "bench_client", "--scenario", "merge-2p",
               "--episodes", str(lockstep), "--rounds", "1", "--pool-episodes", "0",
               "--lockstep", str(lockstep)]  # fmt: skip
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    (row,) = [line.split() for line in done.stdout.splitlines() if line.startswith("merge-2p")]
    assert row[1] == str(lockstep) and row[-2] == "yes", done.stdout  # identical rows
    assert ("episodes side by side: up to 2" in done.stdout) == (lockstep > 1)
    assert "workers: not compared (--pool-episodes 0)" in done.stdout
