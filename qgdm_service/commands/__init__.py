"""Sub-commands of ``qgdm``; shared helpers for reading input and reporting errors."""

from __future__ import annotations

import sys
from pathlib import Path


def read_input(source: str, command: str) -> bytes | None:
    """The bytes of FILE, or of stdin for ``-``; ``None`` (after a one-line error) if unreadable."""
    try:
        return sys.stdin.buffer.read() if source == "-" else Path(source).read_bytes()
    except OSError as exc:
        fail(command, f"cannot read {source}: {exc.strerror or exc}")
        return None


def fail(command: str, message: str) -> int:
    """Print ``qgdm COMMAND: error: MESSAGE`` on one line of stderr; return exit code 2."""
    print(f"qgdm {command}: error: {' '.join(str(message).split())}", file=sys.stderr)
    return 2
