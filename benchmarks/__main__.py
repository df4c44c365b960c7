"""``python -m benchmarks [NAME ...] [OPTIONS]``: run benchmark modules and print their tables.

A benchmark is a module ``benchmarks/<name>.py`` defining ``main(argv: list[str]) -> int``. With
no names every such module runs (lower layers first, see ``ORDER``); the options after the names
(e.g. ``--check``) are passed to each module. The exit code is the largest one returned.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from pathlib import Path

ORDER = ("engine", "decide", "service", "cosim")
"""Benchmarks listed here run first, in this order; any others follow alphabetically."""


def available() -> list[str]:
    """Names of the modules in this package that may be benchmarks, in running order."""
    names = [m.name for m in pkgutil.iter_modules([str(Path(__file__).parent)])]
    names = [n for n in names if not n.startswith("_")]
    return sorted(names, key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER), n))


def main(argv: list[str]) -> int:
    split = next((i for i, a in enumerate(argv) if a.startswith("-")), len(argv))
    names, options = argv[:split], argv[split:]
    known = available()
    unknown = [n for n in names if n not in known]
    if unknown:
        print(f"benchmarks: error: unknown benchmark(s) {', '.join(unknown)}; "
              f"known: {', '.join(known)}", file=sys.stderr)  # fmt: skip
        return 2
    code = 0
    for name in names or known:
        run = getattr(importlib.import_module(f"benchmarks.{name}"), "main", None)
        if not callable(run):
            if names:
                print(f"benchmarks: error: benchmarks.{name} has no main(argv)", file=sys.stderr)
                return 2
            continue  # a helper module, not a benchmark
        print(f"== {name} ==", flush=True)
        code = max(code, int(run(list(options)) or 0))
        print(flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
