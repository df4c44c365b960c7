"""A resumable results store: one CSV line per finished episode in ``<run>/episodes.csv``.

A row is written (one ``write`` of the whole line, flushed and fsynced) as soon as its episode
ends, so an interrupted run loses at most the episodes in flight; re-running skips every
(scenario, method, episode) already stored. Every line is read on its own and checked
(:mod:`qgdm_service.evaluation.rows`): a damaged line costs that line only, is reported with its
line number, and its episode is played again on resume. A writer holds an exclusive lock on the
run folder (``run.lock``) and, before its first row, moves damaged lines aside into
``episodes.damaged`` (a torn last line is one). ``run.json`` holds the run's settings and its
identity (the settings that define the rows): a writer with another identity is refused while
rows are stored. ``run.json`` is replaced atomically, never rewritten in place. A file from
before a shared column (e.g. ``shared``) is written on without it while its rows hold the
column's default, and replaced atomically, every line kept, by one with the column added when
a row needs another value.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import json
import os
import socket
import tempfile
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO, Any, NamedTuple

from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.evaluation.rows import (
    DamagedLine,
    columns,
    default_cells,
    encode_line,
    from_row,
    parse_line,
    required_columns,
    to_row,
)

EPISODES_FILE = "episodes.csv"
DAMAGED_FILE = "episodes.damaged"
RUN_FILE = "run.json"
LOCK_FILE = "run.lock"
IDENTITY = "identity"
"""Key of the run identity in ``run.json``."""


class StoreError(OSError):
    """A results store that cannot be used as asked; the text says why and what to do.

    An OSError, so a front end that reports I/O errors as one line reports these too.
    """


class StoreLocked(StoreError):
    """Another writer holds the run folder's lock."""


class RunMismatch(StoreError):
    """The run identity differs from the one the stored rows were played with."""

    def __init__(self, message: str, differences: dict[str, tuple[Any, Any]]) -> None:
        super().__init__(message)
        self.differences = differences
        """Setting -> (stored value, this run's value); a missing side is None."""


class DamagedStore(StoreError):
    """A file of the store that cannot be read at all (the header line, or ``run.json``)."""


class RowProblem(NamedTuple):
    """A line of ``episodes.csv`` that was not read, and why."""

    line: int
    """1-based line number in the file."""
    reason: str

    def __str__(self) -> str:
        return f"{EPISODES_FILE} line {self.line}: {self.reason}"


class StoreContents(NamedTuple):
    """What :meth:`ResultsStore.read` found: the episodes and the lines it could not read."""

    header: list[str]
    records: list[EpisodeRecord]
    """Every readable episode, in file order (a later duplicate wins)."""
    rows: list[list[str]]
    """The cells of each record's line, as stored (one per header column)."""
    problems: list[RowProblem]


class _Line(NamedTuple):
    number: int
    raw: bytes
    cells: list[str]
    record: EpisodeRecord | None
    problem: RowProblem | None


class ResultsStore:
    """The episodes of one run directory; ``record_type`` is the row type read back."""

    def __init__(
        self, run_dir: str | Path, record_type: type[EpisodeRecord] = EpisodeRecord
    ) -> None:
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / EPISODES_FILE
        self.record_type = record_type
        self._header: list[str] | None = None
        self._lock: IO[str] | None = None
        self.set_aside: list[RowProblem] = []
        """Damaged lines this store moved to ``episodes.damaged`` when it began writing."""

    # reading -----------------------------------------------------------------------------

    def read(self) -> StoreContents:
        """Every readable episode and every line that is not one (DamagedStore: bad header)."""
        header, lines = self._lines()
        readable: dict[tuple[str, str, int], _Line] = {}
        for line in lines:
            if line.record is not None:
                readable[line.record.key()] = line
        records = [line.record for line in readable.values() if line.record is not None]
        rows = [line.cells for line in readable.values()]
        problems = [line.problem for line in lines if line.problem is not None]
        return StoreContents(header, records, rows, problems)

    def records(self) -> list[EpisodeRecord]:
        """Every readable stored episode, in file order (a later duplicate wins)."""
        return self.read().records

    def problems(self) -> list[RowProblem]:
        """The lines of ``episodes.csv`` that could not be read."""
        return self.read().problems

    def done(self) -> set[tuple[str, str, int]]:
        """Keys of the stored episodes (a damaged line's episode is not done)."""
        return {record.key() for record in self.records()}

    def header(self) -> list[str]:
        """The column names of the stored file ([] if there is none yet)."""
        return self._lines()[0]

    def set_aside_count(self) -> int:
        """How many damaged lines earlier writers moved to ``episodes.damaged``."""
        path = self.run_dir / DAMAGED_FILE
        return path.read_bytes().count(b"\n") if path.exists() else 0

    def _lines(self) -> tuple[list[str], list[_Line]]:
        """The header and every data line, each decoded on its own."""
        data = self.path.read_bytes() if self.path.exists() else b""
        pieces = data.split(b"\n")
        if len(pieces) < 2:  # no file, or a header cut before its newline
            return [], []
        header = self._parse_header(pieces[0])
        lines = [self._line(n, raw, header) for n, raw in enumerate(pieces[1:-1], start=2)]
        if pieces[-1]:
            problem = RowProblem(len(pieces), "cut short (a writer stopped mid-row)")
            lines.append(_Line(len(pieces), pieces[-1], [], None, problem))
        return header, lines

    def _parse_header(self, raw: bytes) -> list[str]:
        try:
            text = raw.decode()
            header = parse_line(text, len(next(csv.reader([text]), [])))
        except (UnicodeDecodeError, DamagedLine) as exc:
            raise DamagedStore(
                f"{self.path} line 1 (the header) is damaged ({exc}): no row can be read;"
                " restore the file or start a new run folder"
            ) from None
        missing = [name for name in required_columns() if name not in header]
        if missing or len(set(header)) != len(header):
            raise DamagedStore(
                f"{self.path} line 1 is not a results header (missing: {', '.join(missing)}"
                " or a repeated column); restore the file or start a new run folder"
            )
        return header

    def _line(self, number: int, raw: bytes, header: list[str]) -> _Line:
        if not raw:
            return _Line(number, raw, [], None, RowProblem(number, "empty line"))
        try:
            text = raw.decode()
        except UnicodeDecodeError as exc:
            reason = f"not UTF-8 (byte 0x{raw[exc.start]:02x} at column {exc.start + 1})"
            return _Line(number, raw, [], None, RowProblem(number, reason))
        try:
            cells = parse_line(text, len(header))
            record = from_row(dict(zip(header, cells, strict=True)), self.record_type)
        except DamagedLine as exc:
            return _Line(number, raw, [], None, RowProblem(number, str(exc)))
        return _Line(number, raw, cells, record, None)

    # writing -----------------------------------------------------------------------------

    @contextlib.contextmanager
    def writing(
        self, identity: Mapping[str, Any] | None = None, settings: Mapping[str, Any] | None = None
    ) -> Iterator[ResultsStore]:
        """Hold the run folder's lock while the block writes (StoreLocked if another has it).

        ``identity``: the settings that define the rows (seed, simulator settings...); refused
        with RunMismatch if rows were stored under another one, else recorded in ``run.json``.
        ``settings``: anything else worth recording (merged into ``run.json``). Damaged lines
        are moved to ``episodes.damaged`` first (listed in :attr:`set_aside`).
        """
        if self._lock is not None:
            raise StoreError(f"{self.run_dir} is already open for writing by this store")
        self._lock = self._acquire()
        try:
            self._repair()
            if identity is not None:
                self._claim(identity)
            if settings:
                self._merge_run(settings)
            yield self
        finally:
            self._lock.close()
            self._lock = None
            self._header = None  # unlocked, the file is anyone's: read it again next time

    def append(self, record: EpisodeRecord) -> None:
        """Store one episode: one fsynced CSV line (the header first in a new file)."""
        with self._locked():
            if self._header is None:
                self._header = self.header()
            header = self._header or columns(type(record))
            row = to_row(record)
            defaults = default_cells()
            extra = [name for name in row if name not in header]
            foreign = [name for name in extra if name not in defaults]
            if foreign:
                raise ValueError(
                    f"{self.path} has no column(s) {', '.join(foreign)}: another kind of run?"
                )
            added = [name for name in extra if row[name] != defaults[name]]
            if added:  # a file from before these columns: give it them, every row kept
                header = self._add_columns(added)
            text = "" if self._header else encode_line(header)
            text += encode_line([row.get(name, "") for name in header])
            with self.path.open("ab") as handle:
                handle.write(text.encode())
                handle.flush()
                os.fsync(handle.fileno())
            self._header = header

    def _add_columns(self, names: list[str]) -> list[str]:
        """Rewrite the file (atomically, under the lock) with the shared columns ``names``
        appended to its header and their default cells to every line; the new header.

        A column missing from a file means its default (see ``default_cells``), so every
        stored row reads back as before; a row that needs another value needs the column.
        """
        self._repair()  # only whole, readable lines are rewritten: no line is lost or doubled
        header, lines = self._lines()
        defaults = default_cells()
        widened = [*header, *names]
        data = encode_line(widened) + "".join(
            encode_line([*line.cells, *(defaults[name] for name in names)]) for line in lines
        )
        _replace(self.path, data.encode())
        self._header = widened
        return widened

    def write_run(self, settings: Mapping[str, Any]) -> None:
        """Record the run's settings (merged with earlier ones) in ``run.json``."""
        if IDENTITY in settings:
            raise ValueError(f"set the run identity with writing(identity=...), not {IDENTITY!r}")
        with self._locked():
            self._merge_run(settings)

    def read_run(self) -> dict[str, Any]:
        """The run's settings and identity ({} if none were written; DamagedStore if bad)."""
        path = self.run_dir / RUN_FILE
        if not path.exists():
            return {}
        try:
            run = json.loads(path.read_bytes())
        except ValueError as exc:  # invalid JSON or UTF-8
            raise DamagedStore(
                f"{path} is damaged ({exc}); restore it or delete it to record the settings anew"
            ) from None
        if not isinstance(run, dict):
            raise DamagedStore(f"{path} does not hold a settings object; restore or delete it")
        return run

    def identity(self) -> dict[str, Any] | None:
        """The recorded run identity (None for a store written without one)."""
        return self.read_run().get(IDENTITY)

    @contextlib.contextmanager
    def _locked(self) -> Iterator[None]:
        """Inside :meth:`writing`, nothing to do; outside, hold the lock for this one write."""
        if self._lock is not None:
            yield
            return
        self._lock = self._acquire()
        try:
            if self._header is None:
                self._repair()
            else:  # another writer may have come and gone since the last call
                self._cut_torn_tail()
                if self._header is not None and self._first_line() != encode_line(self._header):
                    self._header = None  # it gave the file other columns: read them again
            yield
        finally:
            self._lock.close()
            self._lock = None

    def _acquire(self) -> IO[str]:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        handle = (self.run_dir / LOCK_FILE).open("a+")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            owner = handle.read().strip() or "another process"
            handle.close()
            raise StoreLocked(
                f"{self.run_dir} is being written by another run ({owner}); wait for it to"
                " finish or write to another folder"
            ) from None
        handle.seek(0)
        handle.truncate()
        stamp = time.strftime("%Y-%m-%d %H:%M:%S %Z")
        handle.write(f"pid {os.getpid()} on {socket.gethostname()} since {stamp}\n")
        handle.flush()
        return handle

    def _repair(self) -> None:
        """Move damaged lines (a torn last one too) to ``episodes.damaged``; keep the rest."""
        _, lines = self._lines()
        damaged = [line for line in lines if line.problem is not None]
        if not damaged:
            return
        with (self.run_dir / DAMAGED_FILE).open("ab") as handle:
            handle.write(b"".join(line.raw + b"\n" for line in damaged))
            handle.flush()
            os.fsync(handle.fileno())
        header = self.path.read_bytes().split(b"\n", 1)[0] + b"\n"
        kept = b"".join(line.raw + b"\n" for line in lines if line.problem is None)
        _replace(self.path, header + kept)
        self.set_aside += [line.problem for line in damaged if line.problem is not None]

    def _cut_torn_tail(self) -> None:
        """Set a last line without its newline aside (cheap: looks at the last byte only)."""
        if not self.path.exists():
            self._header = None  # removed since: start the file again
            return
        with self.path.open("rb") as handle:
            size = handle.seek(0, os.SEEK_END)
            handle.seek(max(size - 1, 0))
            torn = size > 0 and handle.read(1) != b"\n"
        if torn:
            self._repair()

    def _first_line(self) -> str:
        """The header line of the file, with its newline ("" without a file)."""
        if not self.path.exists():
            return ""
        with self.path.open("rb") as handle:
            return handle.readline().decode(errors="replace")

    def _claim(self, identity: Mapping[str, Any]) -> None:
        """Record ``identity``, refusing one that differs from the stored rows' identity."""
        wanted = json.loads(json.dumps(dict(identity)))
        run = self.read_run()
        stored = run.get(IDENTITY)
        if stored is None:  # written before identities: compare the settings it recorded
            stored = {key: run[key] for key in wanted if key in run}
            stored = {**wanted, **stored}
        differences = {
            key: (stored.get(key), wanted.get(key))
            for key in sorted({*stored, *wanted})
            if stored.get(key) != wanted.get(key)
        }
        if differences and self._has_rows():
            listed = "; ".join(
                f"{k}: stored {a!r}, this run {b!r}" for k, (a, b) in differences.items()
            )
            raise RunMismatch(
                f"{self.run_dir} holds rows of another run ({listed}); use another folder"
                " or the stored settings",
                differences,
            )
        self._write_run_file({**run, IDENTITY: wanted})

    def _has_rows(self) -> bool:
        if not self.path.exists():
            return False
        with self.path.open("rb") as handle:
            handle.readline()
            return bool(handle.read(1))

    def _merge_run(self, settings: Mapping[str, Any]) -> None:
        self._write_run_file({**self.read_run(), **settings})

    def _write_run_file(self, run: Mapping[str, Any]) -> None:
        text = json.dumps(run, indent=2, sort_keys=True) + "\n"
        _replace(self.run_dir / RUN_FILE, text.encode())


def _replace(path: Path, data: bytes) -> None:
    """Write ``path`` atomically: a temporary file beside it, fsynced, then renamed over it."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        os.fchmod(handle, 0o644)  # mkstemp's 0600 would make run.json private
        with os.fdopen(handle, "wb") as out:
            out.write(data)
            out.flush()
            os.fsync(out.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
    directory = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(directory)
    finally:
        os.close(directory)
