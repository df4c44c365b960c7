"""A ``qgdm serve`` replica started for the length of one run (``--serve`` in the front ends).

It runs in its own process (the decisions then cross a real Zenoh session on loopback, as with a
service started by hand), listens on a free port of 127.0.0.1 under a fresh namespace, and is
stopped with SIGTERM (drain, exit 0) when the ``with`` block ends.
"""

from __future__ import annotations

import os
import select
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from types import TracebackType

READY_TIMEOUT_S = 30.0


class EmbeddedServiceError(RuntimeError):
    """The embedded replica did not come up (its stderr tail is in the message)."""


def free_loopback_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class EmbeddedService:
    """``with EmbeddedService() as svc: QGDMClient([svc.endpoint], namespace=svc.namespace)``.

    ``zenoh_config`` (a Zenoh JSON5 file, as for ``qgdm serve --zenoh-config``) carries any
    other setting of the replica's session, e.g. TLS; ``scheme`` ``"tls"`` then listens with
    TLS on the free port. ``cpu_latency_us``: passed on as ``qgdm serve --cpu-latency-us``.
    """

    def __init__(
        self,
        replica_id: str = "embedded",
        log_level: str = "warning",
        *,
        zenoh_config: str | os.PathLike[str] | None = None,
        scheme: str = "tcp",
        cpu_latency_us: int | None = None,
    ) -> None:
        self.port = free_loopback_port()
        self.endpoint = f"{scheme}/127.0.0.1:{self.port}"
        self.zenoh_config = zenoh_config
        self.namespace = f"qgdm-run-{uuid.uuid4().hex[:8]}"
        self.replica_id = replica_id
        self.log_level = log_level
        self.cpu_latency_us = cpu_latency_us
        self.process: subprocess.Popen[str] | None = None
        # A file, not a pipe: a chatty replica must never block on a full pipe.
        self._stderr = tempfile.TemporaryFile(mode="w+")  # noqa: SIM115 (closed in close())

    def __enter__(self) -> EmbeddedService:
        command = [sys.executable, "-m", "qgdm_service.cli", "serve", "--listen", self.endpoint]
        command += ["--namespace", self.namespace, "--replica-id", self.replica_id]
        command += ["--log-level", self.log_level]
        if self.zenoh_config is not None:
            command += ["--zenoh-config", os.fspath(self.zenoh_config)]
        if self.cpu_latency_us is not None:
            command += ["--cpu-latency-us", str(self.cpu_latency_us)]
        self.process = subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            stdin=subprocess.DEVNULL,
            text=True,
            env={k: v for k, v in os.environ.items() if k not in ("RUST_LOG", "ZENOH_CONFIG")},
        )
        deadline = time.monotonic() + READY_TIMEOUT_S
        assert self.process.stdout is not None
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                break
            ready, _, _ = select.select([self.process.stdout], [], [], 0.1)
            if ready and "ready" in self.process.stdout.readline():
                return self
        self._stderr.seek(0)
        tail = self._stderr.read()[-500:].strip()
        self.close()
        raise EmbeddedServiceError(f"qgdm serve did not become ready: {tail}")

    def close(self) -> None:
        """SIGTERM (the replica drains and exits 0); SIGKILL if it does not within 10 s."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process is not None and self.process.stdout is not None:
            self.process.stdout.close()
        self._stderr.close()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
