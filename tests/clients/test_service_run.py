"""qgdm-bench against a real ``qgdm serve`` on 127.0.0.1: same records as in-process."""

import select
import socket
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from clients.cli import main
from qgdm_service.evaluation.store import ResultsStore

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def served(tmp_path):
    """(endpoint, namespace) of one replica, killed at the end of the test."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    endpoint, namespace = f"tcp/127.0.0.1:{port}", f"bench-{uuid.uuid4().hex[:8]}"
    command = [sys.executable, "-m", "qgdm_service.cli", "serve", "--listen", endpoint,
               "--namespace", namespace]  # fmt: skip
    with (tmp_path / "serve.stderr").open("w") as stderr:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=stderr, cwd=ROOT,
                                   text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 20.0
        ready = False
        while time.monotonic() < deadline and process.poll() is None and not ready:
            if select.select([process.stdout], [], [], 0.1)[0]:
                ready = process.stdout.readline().startswith("qgdm serve: ready")
        assert ready, (tmp_path / "serve.stderr").read_text()
        yield endpoint, namespace
    finally:
        process.kill()
        process.wait(timeout=10)
        process.stdout.close()


def test_a_run_through_the_service_matches_the_in_process_run(tmp_path, served):
    endpoint, namespace = served
    common = ["run", "--scenario", "roundabout-3p,merge-3p", "--method", "qgdm-u,mobil",
              "--episodes", "2", "--seed", "21"]  # fmt: skip
    remote = [*common, "--connect", endpoint, "--namespace", namespace, "--timeout", "2"]
    assert main([*remote, "--out", str(tmp_path / "remote")]) == 0
    assert main([*common, "--in-process", "--out", str(tmp_path / "local")]) == 0

    def rows(run):
        return {
            r.key(): (r.outcome, r.duration, r.decisions, r.steps, r.maneuvers, r.mean_speed)
            for r in ResultsStore(run).records()
        }

    remote_rows = rows(tmp_path / "remote")
    assert len(remote_rows) == 8
    assert remote_rows == rows(tmp_path / "local")
    assert all(r.fallbacks == 0 for r in ResultsStore(tmp_path / "remote").records())
