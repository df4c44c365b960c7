"""Structured logging for the service: one ``key=value`` line per event on stderr."""

from __future__ import annotations

import logging
import sys
import time

LEVELS = ("debug", "info", "warning", "error")
LOGGER = logging.getLogger("qgdm.service")


class _KeyValueFormatter(logging.Formatter):
    """``ts=<UTC ISO time> level=<level> event=<event> key=value ...`` (values quoted if needed)."""

    def format(self, record: logging.LogRecord) -> str:
        stamp = time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(record.created))
        fields = {"ts": f"{stamp}.{int(record.msecs):03d}Z", "level": record.levelname.lower()}
        fields["event"] = record.getMessage()
        fields.update(getattr(record, "fields", {}))
        return " ".join(f"{key}={_value(value)}" for key, value in fields.items())


def _value(value: object) -> str:
    text = str(value)
    if not text or any(c.isspace() or c in '"=' for c in text):
        return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    return text


def configure(level: str = "info") -> None:
    """Send the service's events at ``level`` and above to stderr (idempotent)."""
    LOGGER.setLevel(level.upper())
    LOGGER.propagate = False
    if not LOGGER.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(_KeyValueFormatter())
        LOGGER.addHandler(handler)


def event(level: int, name: str, **fields: object) -> None:
    """Log event ``name`` with its fields: ``event(logging.INFO, "ready", replica="A")``."""
    if LOGGER.isEnabledFor(level):
        LOGGER.log(level, name, extra={"fields": fields})
