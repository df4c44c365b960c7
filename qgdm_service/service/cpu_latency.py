"""Keeping idle CPUs out of deep sleep while a replica serves (``qgdm serve --cpu-latency-us``).

A request that reaches an idle replica first waits for the cores to wake: on the benchmark
machine (a 2-core VM) that made a decision over Zenoh cost 0.9-1.7 ms in a highway-env episode
against 0.2-0.5 ms in-process (docs/benchmarks.md). Linux's PM QoS interface lets a process
ask for a bound on that wake-up latency for as long as it holds ``/dev/cpu_dma_latency`` open
with the bound written to it; the kernel then avoids the idle states slower to leave. That is
a machine-wide setting and costs power, so it is asked for, never assumed: opening the device
needs write access to it (usually root), and a replica that cannot is refused at start.
"""

from __future__ import annotations

import contextlib
import os
import struct
from collections.abc import Iterator
from pathlib import Path

__all__ = ["PM_QOS_DEVICE", "CpuLatencyError", "cpu_latency", "held_cpu_latency"]

PM_QOS_DEVICE = Path("/dev/cpu_dma_latency")
MAX_LATENCY_US = 2_000_000_000
"""The kernel's default bound (no request), µs; larger requests are meaningless."""


class CpuLatencyError(RuntimeError):
    """The bound cannot be held: no such device (not Linux), or no write access to it."""


@contextlib.contextmanager
def held_cpu_latency(microseconds: int | None, device: Path = PM_QOS_DEVICE) -> Iterator[None]:
    """For the ``with`` block, ask every CPU to wake within ``microseconds`` (None: ask for
    nothing); the request ends when the block does, however it ends."""
    if microseconds is None:
        yield
        return
    if not 0 <= microseconds <= MAX_LATENCY_US:
        raise CpuLatencyError(f"a CPU latency must be 0..{MAX_LATENCY_US} µs, got {microseconds}")
    try:
        fd = os.open(device, os.O_WRONLY)
    except OSError as exc:
        raise CpuLatencyError(
            f"cannot hold the CPU latency: {device}: {exc.strerror} (Linux PM QoS; it needs "
            "write access to the device, usually root)"
        ) from None
    try:
        os.write(fd, struct.pack("=i", microseconds))
        yield
    finally:
        os.close(fd)


def cpu_latency(device: Path = PM_QOS_DEVICE) -> int:
    """The bound the kernel applies now: the smallest one any process holds, µs."""
    return struct.unpack("=i", device.read_bytes()[:4])[0]
