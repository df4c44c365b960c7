"""A resumable results store: one CSV row per finished episode in ``<run>/episodes.csv``.

A row is written (one ``write`` of the whole line, then flushed) as soon as its episode ends,
so an interrupted run loses at most the episodes in flight; re-running skips every
(scenario, method, episode) already stored. A torn last line (a run killed mid-write has no
final newline) is ignored on reading and cut off before the next row is appended, so its
episode is simply played again. The columns are :func:`columns` of the record type: every
field of the record (a subclass such as the co-simulation's trip adds its own), the derived
flags ``collision`` / ``success`` / ``stuck``, the keep-lane count, and one count column per
pipeline step and per maneuver instead of the ``steps`` / ``maneuvers`` dicts.
"""

from __future__ import annotations

import csv
import io
import json
import os
import types
import typing
from pathlib import Path

import msgspec

from qgdm_service.evaluation.metrics import DECISION_STEPS, EpisodeRecord
from qgdm_service.world.schema import MANEUVERS

EPISODES_FILE = "episodes.csv"
RUN_FILE = "run.json"
OTHER_STEP = "other"
"""Step column of any decision step not in DECISION_STEPS (e.g. a test's scripted policy)."""

_FLAGS = ("collision", "success", "stuck")
_COUNTS = {"steps": (*DECISION_STEPS, OTHER_STEP), "maneuvers": MANEUVERS}


def columns(record_type: type[EpisodeRecord] = EpisodeRecord) -> list[str]:
    """The CSV header for rows of ``record_type``, identifying fields first."""
    names: list[str] = []
    for name in msgspec.structs.fields(record_type):
        if name.name in _COUNTS:
            names += [f"{name.name}_{key}" for key in _COUNTS[name.name]]
        else:
            names.append(name.name)
        if name.name == "outcome":
            names += _FLAGS
        if name.name == "decisions":
            names.append("keep_lane")
    return names


def _cell(value: object) -> object:
    """A field value as a CSV cell: None empty, booleans 0/1, floats in round-trip repr."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return int(value)
    return value


def to_row(record: EpisodeRecord) -> dict[str, object]:
    """The CSV row (column -> cell) of one record."""
    row: dict[str, object] = {}
    for name in record.__struct_fields__:
        value = getattr(record, name)
        if name == "steps":
            known = {key: value.get(key, 0) for key in DECISION_STEPS}
            known[OTHER_STEP] = sum(n for key, n in value.items() if key not in DECISION_STEPS)
            row.update({f"steps_{key}": n for key, n in known.items()})
        elif name == "maneuvers":
            row.update({f"maneuvers_{key}": value.get(key, 0) for key in MANEUVERS})
        else:
            row[name] = _cell(value)
    row.update({flag: int(record.outcome == flag) for flag in _FLAGS})
    row["keep_lane"] = record.keep_lane
    return row


def _optional(annotation: object) -> bool:
    origin = typing.get_origin(annotation)
    return origin in (typing.Union, types.UnionType) and type(None) in typing.get_args(annotation)


def from_row(row: dict[str, str], record_type: type[EpisodeRecord]) -> EpisodeRecord:
    """The record of one CSV row (ValueError if a cell does not parse)."""
    data: dict[str, object] = {}
    for field in msgspec.structs.fields(record_type):
        if field.name in _COUNTS:
            counts = {
                key: int(row[f"{field.name}_{key}"])
                for key in _COUNTS[field.name]
                if row.get(f"{field.name}_{key}") not in (None, "", "0")
            }
            data[field.name] = counts
        else:
            cell = row.get(field.name)
            if cell is None:
                continue  # not a column of this file: the field's default
            if cell == "" and _optional(field.type):
                data[field.name] = None
            elif cell != "" or field.type is str:
                data[field.name] = cell
    try:
        return msgspec.convert(data, record_type, strict=False)
    except msgspec.ValidationError as exc:
        raise ValueError(str(exc)) from None


class ResultsStore:
    """The episodes of one run directory; ``record_type`` is the row type read back."""

    def __init__(
        self, run_dir: str | Path, record_type: type[EpisodeRecord] = EpisodeRecord
    ) -> None:
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / EPISODES_FILE
        self.record_type = record_type
        self._header: list[str] | None = None

    def records(self) -> list[EpisodeRecord]:
        """Every complete stored episode, in file order (a later duplicate wins)."""
        text = self._complete_text()
        rows: dict[tuple[str, str, int], EpisodeRecord] = {}
        reader = csv.DictReader(io.StringIO(text, newline=""))
        width = len(reader.fieldnames or ())
        for row in reader:
            if len(row) != width or None in row.values():
                continue  # not a whole row
            try:
                record = from_row(row, self.record_type)
            except (ValueError, KeyError):
                continue
            rows[record.key()] = record
        return list(rows.values())

    def done(self) -> set[tuple[str, str, int]]:
        """Keys of the stored episodes."""
        return {record.key() for record in self.records()}

    def header(self) -> list[str]:
        """The column names of the stored file ([] if there is none yet)."""
        text = self._complete_text()
        return next(csv.reader(io.StringIO(text, newline="")), [])

    def append(self, record: EpisodeRecord) -> None:
        """Store one episode: one flushed CSV line (the header first in a new file)."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        if self._header is None:
            self._cut_torn_tail()
            self._header = self.header()
        header = self._header or columns(type(record))
        row = to_row(record)
        extra = [name for name in row if name not in header]
        if extra:
            raise ValueError(
                f"{self.path} has no column(s) {', '.join(extra)}: another kind of run?"
            )
        buffer = io.StringIO(newline="")
        if not self._header:
            csv.writer(buffer, lineterminator="\n").writerow(header)
        csv.DictWriter(buffer, header, restval="", lineterminator="\n").writerow(row)
        with self.path.open("a", newline="") as handle:
            handle.write(buffer.getvalue())
            handle.flush()
        self._header = header

    def _complete_text(self) -> str:
        """The file up to its last newline ('' if there is no file)."""
        if not self.path.exists():
            return ""
        with self.path.open(newline="") as handle:
            text = handle.read()
        return text[: text.rfind("\n") + 1]

    def _cut_torn_tail(self) -> None:
        """Drop a last line without its newline (a writer killed mid-line)."""
        if not self.path.exists():
            return
        with self.path.open("rb+") as handle:
            data = handle.read()
            keep = data.rfind(b"\n") + 1
            if keep != len(data):
                handle.truncate(keep)
                os.fsync(handle.fileno())

    def write_run(self, settings: dict) -> None:
        """Record the run's settings (merged with earlier ones) in ``run.json``."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        path = self.run_dir / RUN_FILE
        previous = json.loads(path.read_text()) if path.exists() else {}
        path.write_text(json.dumps({**previous, **settings}, indent=2, sort_keys=True) + "\n")

    def read_run(self) -> dict:
        """The run's settings ({} if none were written)."""
        path = self.run_dir / RUN_FILE
        return json.loads(path.read_text()) if path.exists() else {}
