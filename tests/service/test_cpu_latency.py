"""``qgdm serve --cpu-latency-us``: the bound is held exactly while the replica runs, and a
replica that cannot hold it says why instead of serving without it."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from qgdm_service.service.cpu_latency import (
    PM_QOS_DEVICE,
    CpuLatencyError,
    cpu_latency,
    held_cpu_latency,
)
from qgdm_service.service.embedded import EmbeddedService

can_hold = pytest.mark.skipif(
    not (PM_QOS_DEVICE.exists() and os.access(PM_QOS_DEVICE, os.W_OK)),
    reason=f"{PM_QOS_DEVICE} is not writable here (Linux PM QoS, usually root only)",
)


def test_no_bound_asks_for_nothing(tmp_path):
    with held_cpu_latency(None, device=tmp_path / "absent"):
        pass


def test_a_device_that_cannot_be_opened_is_a_readable_error(tmp_path):
    refused = pytest.raises(CpuLatencyError, match=r"absent: No such file.*write access")
    with refused, held_cpu_latency(0, device=tmp_path / "absent"):
        pytest.fail("the block must not run without the bound")


@pytest.mark.parametrize("microseconds", [-1, 2_000_000_001])
def test_a_bound_outside_the_kernels_range_is_refused(tmp_path, microseconds):
    refused = pytest.raises(CpuLatencyError, match=r"0\.\.2000000000")
    with refused, held_cpu_latency(microseconds, device=tmp_path / "absent"):
        pass


@can_hold
def test_the_bound_holds_inside_the_block_and_ends_with_it():
    before = cpu_latency()
    with held_cpu_latency(0):
        assert cpu_latency() == 0
    assert cpu_latency() == before


@can_hold
def test_a_replica_holds_the_bound_while_it_serves_and_releases_it_on_exit(replicas):
    before = cpu_latency()
    replica = replicas.start("held", (), "--cpu-latency-us", "0", "--log-level", "info")
    assert cpu_latency() == 0
    assert "event=cpu_latency_held microseconds=0" in replica.stderr()
    assert replica.terminate() == 0
    assert cpu_latency() == before


def test_serve_refuses_a_negative_bound_before_listening():
    done = subprocess.run(
        [sys.executable, "-m", "qgdm_service.cli", "serve", "--cpu-latency-us", "-5"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert "qgdm serve: error: a CPU latency must be 0..2000000000 µs, got -5" in done.stderr


@can_hold
def test_an_embedded_replica_passes_the_bound_on():
    before = cpu_latency()
    with EmbeddedService(cpu_latency_us=0):
        assert cpu_latency() == 0
    assert cpu_latency() == before
