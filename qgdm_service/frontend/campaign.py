"""Campaign files: a whole study in one TOML file, read into a :class:`Campaign`.

A campaign names its front end (``front_end = "qgdm-bench"``), its results folder
(``output``), how its tasks run (``[executor]``: ``executor``, ``ray_address``, ``workers``, the
values of the shared executor options), and its runs: every ``[[run]]`` table is one run of the
front end's ``run`` command, its keys that command's options without the leading dashes
(``episodes = 1000``, ``in-process = true``), with ``[defaults]`` under every run and an
optional ``folder`` (a sub-folder of ``output``; default ``output`` itself). A list value is a
comma-separated option for a front end that takes one (qgdm-bench's ``scenario``) or one run per
item for one that does not (qgdm-cosim's ``method``): the front end says which (see
:func:`expand`). ``report = false`` skips the reports written at the end, ``plots = false``
their plots. Relative folders are relative to the current directory, as on the command line.
"""

from __future__ import annotations

import itertools
import json
import tomllib
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Generic, NamedTuple, TypeVar

from qgdm_service.frontend.executor_options import ExecutorOptions

if TYPE_CHECKING:
    from qgdm_service.frontend.service import ServiceOptions

TOP_KEYS = {"front_end", "output", "report", "plots", "executor", "defaults", "run"}
EXECUTOR_KEYS = {"executor", "ray_address", "workers"}
CAMPAIGN_LEVEL = {"out", "executor", "ray-address", "workers"}
"""Options a run table may not set: the campaign sets them for every run."""

Value = str | int | float | bool | list | dict
SettingsT = TypeVar("SettingsT")


class CampaignPlay(NamedTuple, Generic[SettingsT]):
    """One run of a campaign file, as a front end reads it: what it plays (the front end's
    ``RunSettings``), where decisions come from, its folder, whether it prints progress, whether
    it shares settled episodes (:mod:`~qgdm_service.frontend.sharing`)."""

    settings: SettingsT
    service: ServiceOptions
    out: Path
    quiet: bool
    share_settled: bool = False


class CampaignError(ValueError):
    """A campaign file that cannot be run as written (the text says where and why)."""


@dataclass(frozen=True)
class CampaignRun:
    """One run of the front end: its results folder and its ``run`` options (dashed names)."""

    folder: Path
    options: Mapping[str, Value]


@dataclass(frozen=True)
class Campaign:
    """A campaign file, read and checked (the front end checks its runs' options)."""

    path: Path
    front_end: str
    output: Path
    executor: ExecutorOptions
    runs: tuple[CampaignRun, ...]
    report: bool = True
    plots: bool = True

    def folders(self) -> list[Path]:
        """The results folders of the runs, each once, in the order of the file."""
        return list(dict.fromkeys(run.folder for run in self.runs))


def load_campaign(path: Path | str, executor: ExecutorOptions | None = None) -> Campaign:
    """The campaign of the TOML file at ``path``; ``executor``, if given, replaces the file's
    ``[executor]`` (``qgdm campaign FILE --executor ray``). CampaignError if it is not one."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CampaignError(f"cannot read {path}: {exc.strerror or exc}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CampaignError(f"{path} is not a TOML file: {exc}") from None
    _only(data, TOP_KEYS, f"{path}")
    for key in ("front_end", "output"):
        if not isinstance(data.get(key), str) or not data[key]:
            raise CampaignError(f"{path}: `{key}` is required (a string)")
    runs = data.get("run")
    if not isinstance(runs, list) or not runs or not all(isinstance(r, dict) for r in runs):
        raise CampaignError(f"{path}: at least one [[run]] table is required")
    defaults = _table(data, "defaults", path)
    output = Path(data["output"])
    campaign_runs = []
    for number, table in enumerate(runs, 1):
        options = {_dashed(k): v for k, v in {**defaults, **table}.items()}
        folder = options.pop("folder", None)
        refused = sorted(CAMPAIGN_LEVEL & set(options))
        if refused:
            raise CampaignError(
                f"{path}: [[run]] {number} sets {', '.join(refused)}: the campaign sets them"
                " (`output`, [executor])"
            )
        if folder is not None and not isinstance(folder, str):
            raise CampaignError(f"{path}: [[run]] {number}: `folder` must be a string")
        campaign_runs.append(CampaignRun(output / folder if folder else output, options))
    if executor is None:
        table = _table(data, "executor", path)
        _only(table, EXECUTOR_KEYS, f"{path} [executor]")
        try:
            executor = ExecutorOptions(
                kind=table.get("executor", "local"),
                workers=table.get("workers"),
                ray_address=table.get("ray_address"),
            )
        except (TypeError, ValueError) as exc:
            raise CampaignError(f"{path} [executor]: {exc}") from None
    flags = {key: data.get(key, True) for key in ("report", "plots")}
    for key, value in flags.items():
        if not isinstance(value, bool):
            raise CampaignError(f"{path}: `{key}` must be true or false")
    return Campaign(path, data["front_end"], output, executor, tuple(campaign_runs), **flags)


def expand(options: Mapping[str, Value], keys: Collection[str]) -> list[dict[str, Value]]:
    """One options dict per combination of the list values of ``keys`` (the front end's
    single-valued options), in the order of the file."""
    listed = [key for key in options if key in keys and isinstance(options[key], list)]
    combinations = itertools.product(*(options[key] for key in listed))
    return [{**options, **dict(zip(listed, values, strict=True))} for values in combinations]


def option_argv(options: Mapping[str, Value]) -> list[str]:
    """The command-line options of ``options``: ``--key value``; true: ``--key``, false:
    left out; a list: comma-separated; a table: JSON."""
    argv: list[str] = []
    for key, value in options.items():
        if value is True:
            argv.append(f"--{key}")
        elif value is False:
            continue
        elif isinstance(value, list):
            argv += [f"--{key}", ",".join(str(item) for item in value)]
        elif isinstance(value, dict):
            argv += [f"--{key}", json.dumps(value, sort_keys=True)]
        else:
            argv += [f"--{key}", str(value)]
    return argv


def _dashed(key: str) -> str:
    return key.replace("_", "-")


def _table(data: Mapping[str, object], key: str, path: Path) -> dict:
    table = data.get(key, {})
    if not isinstance(table, dict):
        raise CampaignError(f"{path}: `{key}` must be a table ([{key}])")
    return table


def _only(data: Mapping[str, object], known: set[str], where: str) -> None:
    unknown = sorted(set(data) - known)
    if unknown:
        raise CampaignError(
            f"{where}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}"
        )
