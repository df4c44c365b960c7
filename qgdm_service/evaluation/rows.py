"""One episode record as one CSV line of ``episodes.csv``, and the strict check of a stored line.

The columns are :func:`columns` of the record type: every field of the record (a subclass such
as the co-simulation's trip adds its own), the derived flags ``collision`` / ``success`` /
``stuck``, the keep-lane count, and one count column per pipeline step and per maneuver instead
of the ``steps`` / ``maneuvers`` dicts.

A stored line is accepted only if it is exactly what the writer would have written: it decodes
as UTF-8, parses as one CSV row of the header's width, re-encodes to the same text (so a stray
quote anywhere is caught, even inside a name), every cell has its column's type, and the derived
cells agree with the fields they derive from. Anything else is a damaged line, rejected alone.
"""

from __future__ import annotations

import csv
import functools
import io
import re
import types
import typing

import msgspec

from qgdm_service.evaluation.metrics import DECISION_STEPS, OUTCOMES, EpisodeRecord
from qgdm_service.world.schema import MANEUVERS

OTHER_STEP = "other"
"""Step column of any decision step not in DECISION_STEPS (e.g. a test's scripted policy)."""

FLAGS = ("collision", "success", "stuck")
COUNTS = {"steps": (*DECISION_STEPS, OTHER_STEP), "maneuvers": MANEUVERS}

_INT = re.compile(r"-?\d+")
_COUNT = re.compile(r"\d+")
_FLOAT = re.compile(r"-?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?|-?inf|nan")
_KINDS = {int: "int", float: "float", str: "str"}
_NAMED = ("scenario", "method")
"""String fields that may not be empty."""


@functools.cache
def _fields(record_type: type[EpisodeRecord]) -> tuple[msgspec.structs.FieldInfo, ...]:
    """The fields of a record type (resolving their annotations is slow: once per type)."""
    return msgspec.structs.fields(record_type)


class DamagedLine(ValueError):
    """A stored line that is not a row the writer could have written; the text says why."""


def column_kinds(record_type: type[EpisodeRecord] = EpisodeRecord) -> dict[str, str]:
    """Column -> kind of its cells ('str', 'int', 'float', 'outcome', 'flag'; '?': may be
    empty), in header order: identifying fields first."""
    kinds: dict[str, str] = {}
    for field in _fields(record_type):
        if field.name in COUNTS:
            kinds.update({f"{field.name}_{key}": "int" for key in COUNTS[field.name]})
        elif field.name == "outcome":
            kinds["outcome"] = "outcome"
        else:
            kind = _KINDS.get(_base(field.type), "str")  # type: ignore[call-overload]
            kinds[field.name] = kind + "?" if _optional(field.type) else kind
        if field.name == "outcome":
            kinds.update(dict.fromkeys(FLAGS, "flag"))
        if field.name == "decisions":
            kinds["keep_lane"] = "int"
    return kinds


CLOCK_COLUMNS = frozenset(("decision_ms", "decision_p50_ms", "decision_p99_ms", "wall_s"))
"""Columns that measure the machine's clock, not the episode."""
NOT_REPLAYED = CLOCK_COLUMNS | {"shared"}
"""Columns a replay does not compare: the clock's, and which row a copy came from (a replay
plays the episode, so its row is never a copy)."""


def required_columns() -> list[str]:
    """The columns every results file has: the shared fields without a default, the flags
    and the keep-lane count (other columns came later, or belong to one front end)."""
    fields = _fields(EpisodeRecord)
    names = {f.name for f in fields if not _has_default(f)} | {*FLAGS, "keep_lane"}
    return [name for name in columns() if name in names]


def default_cells() -> dict[str, str]:
    """The cell of each shared column with a default, as a row without that column means it."""
    cells: dict[str, str] = {}
    for field in _fields(EpisodeRecord):
        if field.name in COUNTS:
            cells.update({f"{field.name}_{key}": "0" for key in COUNTS[field.name]})
        elif field.default is not msgspec.NODEFAULT:
            cells[field.name] = _cell(field.default)
    return cells


def columns(record_type: type[EpisodeRecord] = EpisodeRecord) -> list[str]:
    """The CSV header for rows of ``record_type``, identifying fields first."""
    return list(column_kinds(record_type))


def _cell(value: object) -> str:
    """A field value as a CSV cell: None empty, booleans 0/1, floats in round-trip repr."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(int(value))
    return str(value)


def to_row(record: EpisodeRecord) -> dict[str, str]:
    """The CSV row (column -> cell) of one record."""
    row: dict[str, str] = {}
    for name in record.__struct_fields__:
        value = getattr(record, name)
        if name == "steps":
            known = {key: value.get(key, 0) for key in DECISION_STEPS}
            known[OTHER_STEP] = sum(n for key, n in value.items() if key not in DECISION_STEPS)
            row.update({f"steps_{key}": str(n) for key, n in known.items()})
        elif name == "maneuvers":
            row.update({f"maneuvers_{key}": str(value.get(key, 0)) for key in MANEUVERS})
        else:
            row[name] = _cell(value)
    row.update({flag: str(int(record.outcome == flag)) for flag in FLAGS})
    row["keep_lane"] = str(record.keep_lane)
    return row


def encode_line(cells: list[str]) -> str:
    """One CSV line (with its newline) of ``cells``; ValueError if a cell holds a line break."""
    if any("\n" in cell or "\r" in cell for cell in cells):
        raise ValueError("a cell holds a line break: one row must stay one line")
    buffer = io.StringIO(newline="")
    csv.writer(buffer, lineterminator="\n").writerow(cells)
    return buffer.getvalue()


def parse_line(text: str, width: int) -> list[str]:
    """The cells of one stored line (without its newline), checked to be a canonical row."""
    cells = next(csv.reader([text]), [])
    if len(cells) != width:
        quote = " (a stray quote?)" if '"' in text else ""
        raise DamagedLine(f"{len(cells)} cells, the header has {width}{quote}")
    if encode_line(cells) != text + "\n":
        raise DamagedLine("not a row as written (a stray or missing quote?)")
    return cells


def _optional(annotation: object) -> bool:
    origin = typing.get_origin(annotation)
    return origin in (typing.Union, types.UnionType) and type(None) in typing.get_args(annotation)


def _base(annotation: object) -> object:
    """``X`` of ``X | None``."""
    if _optional(annotation):
        (inner,) = [a for a in typing.get_args(annotation) if a is not type(None)]
        return inner
    return annotation


def _has_default(field: msgspec.structs.FieldInfo) -> bool:
    return field.default is not msgspec.NODEFAULT or field.default_factory is not msgspec.NODEFAULT


def _check(name: str, cell: str, annotation: object) -> None:
    if cell == "" and _optional(annotation):
        return
    kind = _base(annotation)
    if kind is int and not _INT.fullmatch(cell):
        raise DamagedLine(f"{name}={cell!r} is not an integer")
    if kind is float and not (_FLOAT.fullmatch(cell) or _INT.fullmatch(cell)):
        raise DamagedLine(f"{name}={cell!r} is not a number")
    if name == "outcome" and cell not in OUTCOMES:
        raise DamagedLine(f"outcome={cell!r} is not one of {', '.join(OUTCOMES)}")
    if name in _NAMED and not cell:
        raise DamagedLine(f"{name} is empty")


def from_row(row: dict[str, str], record_type: type[EpisodeRecord]) -> EpisodeRecord:
    """The record of one CSV row, every cell checked against its type (DamagedLine if not)."""
    data: dict[str, object] = {}
    for field in _fields(record_type):
        if field.name in COUNTS:
            counts = {}
            for key in COUNTS[field.name]:
                cell = row.get(f"{field.name}_{key}")
                if cell is not None and not _COUNT.fullmatch(cell):
                    raise DamagedLine(f"{field.name}_{key}={cell!r} is not a count")
                if cell not in (None, "0"):
                    counts[key] = int(cell)
            data[field.name] = counts
            continue
        cell = row.get(field.name)
        if cell is None or (cell == "" and _has_default(field) and not _optional(field.type)):
            continue  # not a column of this file, or a row of a record type without it
        _check(field.name, cell, field.type)
        if cell == "" and _optional(field.type):
            data[field.name] = None
        elif cell != "" or field.type is str:
            data[field.name] = cell
    try:
        record = msgspec.convert(data, record_type, strict=False)
    except msgspec.ValidationError as exc:
        raise DamagedLine(str(exc)) from None
    _check_derived(row, record)
    return record


def _check_derived(row: dict[str, str], record: EpisodeRecord) -> None:
    """The flag and keep-lane cells must agree with the outcome and the counts."""
    written = to_row(record)
    for name in (*FLAGS, "keep_lane"):
        if name in row and row[name] != written[name]:
            raise DamagedLine(f"{name}={row[name]!r} contradicts the row ({written[name]!r})")
