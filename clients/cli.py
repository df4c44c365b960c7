"""`qgdm-bench`: not yet available (see the project's issues)."""

import sys


def main() -> int:
    print(
        "qgdm-bench: not yet available in this version;"
        " use 'qgdm solve' for the engine.",
        file=sys.stderr,
    )
    return 1


if __name__ == "__main__":
    sys.exit(main())
