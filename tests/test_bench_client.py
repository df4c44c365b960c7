"""The front-end benchmark runs end to end on its smallest settings: one episode through each
path (in-process, an embedded replica, the raw wire), the same rows all three ways, and no
worker comparison when none is asked for."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_one_episode_per_path_plays_the_same_rows_and_skips_the_worker_comparison():
    command = [sys.executable, "-m", "benchmarks", "bench_client", "--scenario", "merge-2p",
               "--episodes", "1", "--rounds", "1", "--pool-episodes", "0"]  # fmt: skip
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    (row,) = [line.split() for line in done.stdout.splitlines() if line.startswith("merge-2p")]
    assert row[1] == "1" and row[-2] == "yes", done.stdout  # one episode, identical rows
    assert "workers: not compared (--pool-episodes 0)" in done.stdout
