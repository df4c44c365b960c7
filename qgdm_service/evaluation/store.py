"""A resumable results store: one JSON line per finished episode in ``<run>/episodes.jsonl``.

A row is appended (and flushed) as soon as its episode ends, so an interrupted run loses at
most the episodes in flight; re-running skips every (scenario, method, episode) already stored.
A torn last line (a run killed mid-write) is ignored on reading.
"""

from __future__ import annotations

import json
from pathlib import Path

import msgspec

from qgdm_service.evaluation.metrics import EpisodeRecord

EPISODES_FILE = "episodes.jsonl"
RUN_FILE = "run.json"

_decoder = msgspec.json.Decoder(EpisodeRecord)
_encoder = msgspec.json.Encoder()


class ResultsStore:
    """The episodes of one run directory."""

    def __init__(self, run_dir: str | Path) -> None:
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / EPISODES_FILE

    def records(self) -> list[EpisodeRecord]:
        """Every complete stored episode, in file order (a later duplicate wins)."""
        if not self.path.exists():
            return []
        rows: dict[tuple[str, str, int], EpisodeRecord] = {}
        with self.path.open("rb") as handle:
            for line in handle:
                if not line.strip():
                    continue
                try:
                    record = _decoder.decode(line)
                except msgspec.DecodeError:
                    continue
                rows[record.key()] = record
        return list(rows.values())

    def done(self) -> set[tuple[str, str, int]]:
        """Keys of the stored episodes."""
        return {record.key() for record in self.records()}

    def append(self, record: EpisodeRecord) -> None:
        """Store one episode (one flushed line)."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        with self.path.open("ab") as handle:
            handle.write(_encoder.encode(record) + b"\n")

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
