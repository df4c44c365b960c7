"""The service benchmark runs end to end on small settings: every yardstick answers (the echo,
the bare decider, the replicas), the split of the p50 is printed, and no decision falls back."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_a_short_run_measures_every_path_and_splits_what_the_service_adds():
    command = [sys.executable, "-m", "benchmarks", "service", "--requests", "40",
               "--batches", "4", "--batch", "5", "--seconds", "0.3"]  # fmt: skip
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    table = lines[lines.index(next(x for x in lines if x.startswith("round trip"))) + 1 :][:4]
    p50 = {line[:22].strip(): float(line[22:].split()[0]) for line in table}
    assert set(p50) == {"echo", "bare decider", "service", "in-process"}, done.stdout
    assert all(us > 0 for us in p50.values()), done.stdout
    split = re.search(r"costs (-?\d+) µs more .* code \(replica, client\) (-?\d+) µs", done.stdout)
    assert split is not None, done.stdout
    assert "PASS  no fallback decision during the run (0)" in done.stdout
