"""The decision service on Zenoh: the replica (``server``) and its clients (``client``)."""

from .client import DecisionError, InProcessClient, Pending, QGDMClient, ServiceUnavailable
from .fallback import FALLBACK_ACCEL, fallback_decision
from .transport import DEFAULT_ENDPOINT, DEFAULT_NAMESPACE, ConfigError, Keys

__all__ = [
    "DEFAULT_ENDPOINT",
    "DEFAULT_NAMESPACE",
    "FALLBACK_ACCEL",
    "ConfigError",
    "DecisionError",
    "InProcessClient",
    "Keys",
    "Pending",
    "QGDMClient",
    "ServiceUnavailable",
    "fallback_decision",
]
