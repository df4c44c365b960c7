"""Today's qgdm-bench still plays the stored campaign's episodes, of every scenario, into the
same rows (the campaign was regenerated with today's world model)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_five_random_campaign_episodes_replay_into_identical_rows():
    command = [sys.executable, "-m", "benchmarks.replay_check", "--episodes", "5",
               "--sample-seed", "3", "--check"]  # fmt: skip
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "5 campaign episode(s) replayed" in done.stdout and "5 identical" in done.stdout
