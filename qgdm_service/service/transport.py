"""What the server and its clients share: the key expressions and the Zenoh session config."""

from __future__ import annotations

import ipaddress
import json
import os
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zenoh

from ..world.schema import MAX_PAYLOAD_BYTES
from . import json5

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
DEFAULT_NAMESPACE = "qgdm"
DEFAULT_SPIN_S = 0.0005
"""How long a client polls for a reply before it sleeps (:func:`first_reply`), s."""
MODES = ("peer", "client", "router")
MAX_MESSAGE_BYTES = MAX_PAYLOAD_BYTES + (64 << 10)
"""Zenoh's limit on one received message (``transport/link/rx/max_message_size``): the
service's payload limit plus room for keys and headers, so an oversized query is dropped by
Zenoh as its fragments arrive instead of being reassembled in memory (Zenoh's default: 1 GiB)."""


@dataclass(frozen=True)
class Keys:
    """The key expressions of one namespace (``qgdm`` unless told otherwise)."""

    namespace: str = DEFAULT_NAMESPACE

    @property
    def decide(self) -> str:
        """Served by every replica: Zenoh picks one (failover, not load balancing)."""
        return f"{self.namespace}/decide"

    @property
    def status(self) -> str:
        """Served by every replica: a query with target ALL collects them all."""
        return f"{self.namespace}/status"

    @property
    def alive_glob(self) -> str:
        """Matches the liveliness token of every replica."""
        return f"{self.namespace}/alive/*"

    def alive(self, replica: str) -> str:
        return f"{self.namespace}/alive/{replica}"

    def replica_decide(self, replica: str) -> str:
        return f"{self.namespace}/replica/{replica}/decide"

    def replica_status(self, replica: str) -> str:
        return f"{self.namespace}/replica/{replica}/status"

    def replica_of(self, alive_key: str) -> str:
        """The replica id in a liveliness key ``<namespace>/alive/<id>``."""
        return alive_key.rsplit("/", 1)[-1]


class ConfigError(ValueError):
    """A Zenoh configuration that cannot be used (unreadable file, bad value)."""


def build_config(
    *,
    mode: str | None = None,
    listen: list[str] | None = None,
    connect: list[str] | None = None,
    config_file: str | Path | None = None,
    default_mode: str = "peer",
    default_listen: Sequence[str] = (),
    default_connect: Sequence[str] = (),
) -> zenoh.Config:
    """A Zenoh config: the file's settings, the explicit options on top, defaults for the rest.

    The file is ``config_file``, else the one named by ``$ZENOH_CONFIG``. An option overrides
    only the setting it names (``connect`` the connect endpoints, and so on); None means "not
    given". What neither the file nor an option sets gets the defaults: ``default_mode``,
    listening on ``default_listen`` only (never Zenoh's all-interfaces default; nowhere in
    client mode), connecting to ``default_connect``, multicast scouting off (nothing is
    reachable beyond what was asked for) and messages limited to ``MAX_MESSAGE_BYTES``.
    """
    if mode is not None and mode not in MODES:
        raise ConfigError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if config_file is None:
        config_file = os.environ.get(zenoh.Config.DEFAULT_CONFIG_PATH_ENV) or None
    config, named = _load(config_file)

    def unset(key: str) -> bool:
        return not json5.has_path(named, key)

    try:
        if mode is not None or unset("mode"):
            config.insert_json5("mode", json.dumps(mode or default_mode))
        if listen is not None:
            config.insert_json5("listen/endpoints", json.dumps(listen))
        elif unset("listen/endpoints"):
            client = json.loads(config.get_json("mode")) == "client"  # a client listens nowhere
            config.insert_json5("listen/endpoints", json.dumps([] if client else default_listen))
        if connect is not None:
            config.insert_json5("connect/endpoints", json.dumps(connect))
        elif unset("connect/endpoints"):
            config.insert_json5("connect/endpoints", json.dumps(list(default_connect)))
        if unset("scouting/multicast/enabled"):
            config.insert_json5("scouting/multicast/enabled", "false")
        if unset("transport/link/rx/max_message_size"):
            config.insert_json5("transport/link/rx/max_message_size", str(MAX_MESSAGE_BYTES))
    except zenoh.ZError as exc:
        raise ConfigError(f"invalid Zenoh setting: {_readable(exc)}") from None
    return config


def _load(config_file: str | Path | None) -> tuple[zenoh.Config, Any]:
    """Zenoh's config from the file (or its defaults) and the settings the file names."""
    if config_file is None:
        return zenoh.Config(), {}
    try:
        text = Path(config_file).read_text()
        config = zenoh.Config.from_json5(text)
    except OSError as exc:
        raise ConfigError(f"cannot read {config_file}: {exc.strerror or exc}") from None
    except zenoh.ZError as exc:
        raise ConfigError(f"invalid Zenoh config {config_file}: {_readable(exc)}") from None
    try:
        return config, json5.loads(text)
    except json5.JSON5Error as exc:  # Zenoh read it but we cannot tell what it names
        raise ConfigError(f"cannot read the settings of {config_file}: {exc}") from None


ENCRYPTED_PROTOCOLS = ("tls", "quic")


def plain_endpoints_beyond_loopback(config: zenoh.Config) -> list[str]:
    """The listen endpoints of ``config`` that other hosts could reach without TLS."""
    endpoints = json.loads(config.get_json("listen/endpoints"))
    if isinstance(endpoints, dict):  # one list per mode
        endpoints = [e for per_mode in endpoints.values() for e in per_mode or ()]
    return [e for e in endpoints or () if not _private_or_encrypted(e)]


def _private_or_encrypted(endpoint: str) -> bool:
    protocol, _, address = endpoint.partition("/")
    if protocol in ENCRYPTED_PROTOCOLS or protocol.startswith("unix"):
        return True
    host = address.split("#", 1)[0].split("?", 1)[0].rpartition(":")[0].strip("[]")
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name, resolved by Zenoh: it may be anything
        return False


_RUST_LOCATION = re.compile(r"\s+at \S+\.rs:\d+\.?$")


def _readable(exc: Exception) -> str:
    """Zenoh's error text without the Rust source location it ends with."""
    return _RUST_LOCATION.sub("", " ".join(str(exc).split()))


class SessionError(ConfigError):
    """Zenoh could not open the session: a port in use, or (client mode) no router reachable."""


def open_session(config: zenoh.Config) -> zenoh.Session:
    """Open a session, turning Zenoh's failure into a :class:`SessionError`."""
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        raise SessionError(f"cannot open the Zenoh session: {_readable(exc)}") from None


def first_reply(
    replies: zenoh.handlers.Handler, spin: float = DEFAULT_SPIN_S
) -> zenoh.Reply | None:
    """The first reply of a query, or None if it closes without one (timeout, no replier).

    For up to ``spin`` seconds the calling thread polls instead of sleeping: a reply that
    arrives meanwhile is read at once, where a sleeping thread first has to be woken (on the
    benchmark machine that saves about 0.1 ms of a loopback round trip, docs/benchmarks.md).
    The poll holds the interpreter lock, so another thread of the process may wait up to
    ``spin`` for it; 0 sleeps at once.
    """
    if spin > 0.0:
        until = time.perf_counter() + spin
        try:
            while time.perf_counter() < until:
                reply = replies.try_recv()
                if reply is not None:
                    return reply
        except zenoh.ZError:  # closed and empty: no reply will come
            return None
    return next(iter(replies), None)
