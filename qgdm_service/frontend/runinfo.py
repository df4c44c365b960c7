"""``run.json`` of a front end's run: the settings that define its rows, plus provenance.

The identity is what a row's content depends on besides its key (the front end, the seed, the
simulator settings), never which rows a run plays (scenarios, methods, episode count: a run may
be extended) nor how they are computed (workers, executor, service options). One exception: a
run that plays qgdm-a records the learned table qgdm-a decides with, so rows of two tables never
share a folder. Provenance is the package version and, when the code runs from a git clone,
the commit.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

import qgdm_service
from qgdm_service.evaluation.store import ResultsStore
from qgdm_service.world.adaptive import TABLE_NAME
from qgdm_service.world.methods import ADAPTIVE_METHODS

SOURCE_ROOT = Path(qgdm_service.__file__).resolve().parent.parent
"""The folder holding the qgdm_service package (a clone's root when run from one)."""


def git_commit(root: Path = SOURCE_ROOT) -> str | None:
    """The commit checked out at ``root`` if it is a git clone (None otherwise)."""
    if not (root / ".git").exists():
        return None
    try:
        done = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):  # no git on this machine
        return None
    commit = done.stdout.strip() if done.returncode == 0 else ""
    return commit or None


def provenance() -> dict[str, str]:
    """``version`` of the package and ``git_commit`` when run from a clone."""
    info = {"version": qgdm_service.__version__}
    commit = git_commit()
    if commit:
        info["git_commit"] = commit
    return info


def method_identity(plan: Mapping[str, object]) -> dict[str, str]:
    """What the methods of ``plan`` (its ``methods`` list or its one ``method``) add to the
    run's identity: ``qgdm_a_table``, the learned table's name, when qgdm-a is among them."""
    methods = plan.get("methods", [plan.get("method")])
    if not isinstance(methods, list | tuple) or not set(ADAPTIVE_METHODS) & set(methods):
        return {}
    return {"qgdm_a_table": TABLE_NAME}


@contextmanager
def recording(
    store: ResultsStore,
    front_end: str,
    identity: Mapping[str, object],
    settings: Mapping[str, object] | None = None,
    warn: Callable[[str], None] | None = None,
) -> Iterator[ResultsStore]:
    """``store`` open for writing one run (its lock held for the block).

    run.json gets the run's identity (``front_end``, ``identity`` and the
    :func:`method_identity` of ``settings``: what defines the rows; RunMismatch if the stored
    rows have another), ``settings`` (what the run plays, how) and :func:`provenance`.
    ``warn(line)`` hears of each damaged line the store set aside.
    """
    settings = settings or {}
    with store.writing(
        {"front_end": front_end, **identity, **method_identity(settings)},
        {**settings, **provenance()},
    ) as writing:
        for problem in writing.set_aside:
            if warn is not None:
                warn(f"warning: {problem} (set aside in episodes.damaged; played again)")
        yield writing
