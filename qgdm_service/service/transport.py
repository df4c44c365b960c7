"""What the server and its clients share: the key expressions and the Zenoh session config."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import zenoh

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
DEFAULT_NAMESPACE = "qgdm"
MODES = ("peer", "client", "router")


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
    default_listen: tuple[str, ...] | list[str] = (),
) -> zenoh.Config:
    """A Zenoh config: the file's settings (if any), then the explicit options on top.

    Where neither the file nor an option says otherwise, the session runs in ``default_mode``,
    listens on ``default_listen`` only (never Zenoh's all-interfaces default; nowhere in client
    mode) and has multicast scouting off, so nothing is reachable beyond what was asked for.
    """
    if mode is not None and mode not in MODES:
        raise ConfigError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    pristine = zenoh.Config()
    text = ""
    if config_file is None:
        config = zenoh.Config()
    else:
        try:
            text = Path(config_file).read_text()
            config = zenoh.Config.from_json5(text)
        except OSError as exc:
            raise ConfigError(f"cannot read {config_file}: {exc.strerror or exc}") from None
        except zenoh.ZError as exc:
            raise ConfigError(f"invalid Zenoh config {config_file}: {_readable(exc)}") from None

    def untouched(key: str) -> bool:
        return config.get_json(key) == pristine.get_json(key)

    try:
        if mode is not None or untouched("mode"):
            config.insert_json5("mode", json.dumps(mode or default_mode))
        if listen is not None:
            config.insert_json5("listen/endpoints", json.dumps(listen))
        elif untouched("listen/endpoints"):
            client = json.loads(config.get_json("mode")) == "client"  # a client listens nowhere
            config.insert_json5("listen/endpoints", json.dumps([] if client else default_listen))
        if connect is not None:
            config.insert_json5("connect/endpoints", json.dumps(connect))
        if "multicast" not in text:
            config.insert_json5("scouting/multicast/enabled", "false")
    except zenoh.ZError as exc:
        raise ConfigError(f"invalid Zenoh setting: {_readable(exc)}") from None
    return config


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
