"""`qgdm-bench tune STUDY.toml`: the parameter study of qgdm-g's circuit, resumable.

Does any configuration of the paper's EWL family beat classical play? Per scenario family of
the study file, Ray Tune with an Optuna (TPE) search proposes circuits — gamma in [0, π/2], one
operator per player from {H, X, Y, Z, I} or U(theta), psi_0 the equal superposition or one basis
state, the read-out encoding where it matters — served as ``params.quantum`` overrides of
qgdm-g, and scores each on the training seeds: its success rate if its collision rate is at
most the best baseline's (measured on the same seeds first), else minus the excess collision
rate. The best configuration is then played on the evaluation seeds, paired with the methods
the file names, and summarised with Wilson 95 % intervals and exact McNemar tests.

Training and evaluation seeds are disjoint ranges fixed in the file (the command refuses an
overlap): nothing is tuned on the evaluation seeds. Every stage is resumable: the Tune
experiment is restored from its folder, and played episodes are kept (one JSON line each).
The search space and the deciders that play a circuit are :mod:`qgdm_bench.tune_space`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import msgspec

from qgdm_bench.tune_report import write_report
from qgdm_bench.tune_space import (
    Family,
    Study,
    StudyError,
    eu_decider,
    read_study,
    split_entry,
    suggest,
    tuned_decider,
)
from qgdm_service.frontend.measures import COLLISION, SUCCESS
from qgdm_service.frontend.sharing import reached_step_3, shares_first_steps

TUNE_HINT = "pip install 'qgdm-service[ray]' (Ray Tune and optuna)"
TUNED = "tuned"
"""The label of the best configuration's rows in the evaluation."""
CHUNK = 25
"""Most episodes per task: a stopped run loses little, a long label still spreads."""


# ------------------------------------------------------------------- playing episodes


def play(scenario: str, method: str, seeds: Iterable[int], decider: Callable | None) -> list[dict]:
    """Play ``method`` (in-process; ``decider`` replaces it) on each seed: one row per seed."""
    from qgdm_bench.highway.episode import run_episode
    from qgdm_bench.highway.scenarios import make_scenario
    from qgdm_service.world.decide import decide

    env = make_scenario(scenario)
    rows = []
    for seed in seeds:
        record = run_episode(env, decider or decide, scenario, method, seed, seed)
        rows.append(msgspec.to_builtins(record))
    env.close()
    return rows


def rates(rows: list[dict]) -> tuple[float, float]:
    """Collision rate and success rate of ``rows``."""
    n = len(rows)
    return (
        sum(r["outcome"] == COLLISION for r in rows) / n,
        sum(r["outcome"] == SUCCESS for r in rows) / n,
    )


def score(cr: float, sr: float, bound: float) -> float:
    """The objective: SR when CR <= bound, else minus the excess CR (always below any SR)."""
    return sr if cr <= bound + 1e-12 else -(cr - bound)


class Rows:
    """Episodes kept one JSON line each, keyed by (label, seed): a stage resumes where it was."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: dict[tuple[str, int], dict] = {}
        if path.exists():
            for line in path.read_text().splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line torn by a kill: that episode is played again
                self.rows[(row["label"], row["seed"])] = row

    def missing(self, label: str, seeds: range, config: Mapping | None = None) -> list[int]:
        """Seeds of ``label`` not played yet (with ``config``: not played with that circuit,
        so a search that ends on another best circuit plays its evaluation again)."""
        want = None if config is None else dict(config)
        return [
            s
            for s in seeds
            if (label, s) not in self.rows or self.rows[(label, s)].get("config") != want
        ]

    def add(self, label: str, rows: list[dict], extra: Mapping[str, Any] | None = None) -> None:
        """Keep ``rows`` under ``label`` (with ``extra`` keys), appended and flushed at once."""
        with self.path.open("a") as out:
            for row in rows:
                row = {"label": label, **row, **(extra or {})}
                self.rows[(label, row["seed"])] = row
                out.write(json.dumps(row, sort_keys=True) + "\n")
            out.flush()

    def of(self, label: str, seeds: range) -> list[dict]:
        """The rows of ``label`` on ``seeds``, in seed order (every one must be played)."""
        return [self.rows[(label, s)] for s in seeds]


def share(rows: Rows, label: str, entry: str, seeds: range, config: Mapping | None,
          reference: str) -> None:  # fmt: skip
    """Keep, unplayed, the episodes of ``label`` in which ``reference`` (the base method, on
    the same seeds) never reached step 3: steps 1 and 2 do not depend on the probability source,
    the circuit or ``params.eu``, so the episode is the same decision for decision (a copy
    marked ``shared``; the rule is :mod:`qgdm_service.frontend.sharing`'s)."""
    if label == reference or not shares_first_steps(split_entry(entry)[0]):
        return
    method = split_entry(entry)[0]
    copies = [
        {
            **{k: v for k, v in ref.items() if k not in ("label", "config")},
            "method": method,
            "shared": reference,
        }
        for ref in (rows.rows.get((reference, s)) for s in rows.missing(label, seeds, config))
        if ref is not None and not reached_step_3(ref)
    ]
    rows.add(label, copies, {"config": dict(config)} if config else None)


def fill(
    rows: Rows,
    jobs: list[tuple[str, str, range, Mapping | None, Family]],
    workers: int,
    reference: str | None = None,
) -> None:
    """Play every missing episode of ``jobs`` (label, method, seeds, circuit, family) on Ray;
    with ``reference`` (a label played before), the episodes :func:`share` keeps are not played."""
    import ray

    @ray.remote(num_cpus=1)
    def chunk(scenario: str, entry: str, seeds: list[int], config: Mapping | None, family: Family):
        method, eu = split_entry(entry)
        if config is not None:
            decider = tuned_decider(config, family)
        else:
            decider = None if eu == "joint" else eu_decider(eu)
        return play(scenario, method, seeds, decider)

    pending = {}
    for label, method, seeds, config, family in jobs:
        if reference is not None:
            share(rows, label, method, seeds, config, reference)
        todo = rows.missing(label, seeds, config)
        size = max(1, min(CHUNK, math.ceil(len(todo) / (4 * workers))))
        for start in range(0, len(todo), size):
            ref = chunk.remote(family.scenario, method, todo[start : start + size], config, family)
            pending[ref] = (label, config)
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1)
        label, config = pending.pop(done[0])
        rows.add(label, ray.get(done[0]), {"config": dict(config)} if config else None)


# ------------------------------------------------------------------- the stages


def _trial(
    config: dict, family: Family, method: str, seeds: list[int], shared: list[dict], bound: float
) -> dict:
    """One Tune trial: the circuit of ``config`` on the training ``seeds`` where the base method
    reached step 3, plus the ``shared`` episodes of the others (where no circuit plays)."""
    played = play(family.scenario, method, seeds, tuned_decider(config, family))
    cr, sr = rates(played + shared)
    return {"score": score(cr, sr, bound), "cr": cr, "sr": sr}


def search(
    study: Study, family: Family, folder: Path, bound: float, base: list[dict]
) -> list[dict]:
    """Ray Tune + Optuna over the family's circuits; every finished trial, best first (``base``:
    the base method's training rows, whose step-3-free episodes every circuit shares)."""
    from functools import partial

    from ray import tune
    from ray.tune.search.optuna import OptunaSearch

    path = (folder / "tune").resolve()
    trainable = tune.with_resources(
        tune.with_parameters(
            _trial,
            family=family,
            method=study.base_method,
            seeds=[r["seed"] for r in base if reached_step_3(r)],
            shared=[{"outcome": r["outcome"]} for r in base if not reached_step_3(r)],
            bound=bound,
        ),
        {"cpu": 1},
    )
    if tune.Tuner.can_restore(path):
        tuner = tune.Tuner.restore(str(path), trainable=trainable, resume_errored=True)
    else:
        searcher = OptunaSearch(
            space=partial(suggest, family=family), metric="score", mode="max",
            seed=study.sampler_seed,
        )  # fmt: skip
        tuner = tune.Tuner(
            trainable,
            tune_config=tune.TuneConfig(
                search_alg=searcher, num_samples=family.trials, max_concurrent_trials=study.workers
            ),
            run_config=tune.RunConfig(storage_path=str(path.parent), name=path.name, verbose=0),
        )
    grid = tuner.fit()
    trials = [
        {**{k: r.metrics[k] for k in ("score", "cr", "sr")}, "config": dict(r.config)}
        for r in grid
        if r.metrics and "score" in r.metrics
    ]
    trials.sort(key=lambda t: (-t["score"], t["cr"], json.dumps(t["config"], sort_keys=True)))
    return trials


def run_family(study: Study, family: Family, play: bool = True) -> list[str]:
    """Baselines on the training seeds, the search, the best circuit on the evaluation seeds;
    the base method is played first on both, and every other game method shares its episodes
    that never reached step 3 (:func:`share`). ``play=False``: the report of what is kept
    (a method not played on every evaluation seed is left out and named; without the tuned
    circuit's evaluation, the search alone)."""
    folder = study.output / family.scenario
    folder.mkdir(parents=True, exist_ok=True)
    rows = Rows(folder / "episodes.jsonl")
    base = study.base_method
    references = dict.fromkeys((base, *study.baselines))  # the untuned one too
    train, ev = study.training_of(family), study.evaluation_of(family)
    training = [(f"train:{m}", m, train, None, family) for m in references]
    if play:
        fill(rows, training[:1], study.workers)
        fill(rows, training[1:], study.workers, reference=f"train:{base}")
    elif not (folder / "trials.json").exists():
        raise StudyError(f"{family.scenario}: no finished search in {folder} to report")
    try:
        seen = {m: rows.of(f"train:{m}", train) for m in references}
    except KeyError:
        raise StudyError(f"{family.scenario}: the references' training episodes are not all"
                         " played") from None  # fmt: skip
    bound = min(rates(seen[m])[0] for m in study.baselines)
    if play:
        trials = search(study, family, folder, bound, seen[base])
        if not trials:
            raise StudyError(f"{family.scenario}: no trial finished")
        (folder / "trials.json").write_text(
            json.dumps({"bound": bound, "trials": trials}, indent=1)
        )
    else:
        trials = json.loads((folder / "trials.json").read_text())["trials"]
    best = trials[0]["config"]
    labels = list(dict.fromkeys((base, TUNED, *study.compare_of(family))))
    evaluation = [
        (label, base, ev, best, family) if label == TUNED else (label, label, ev, None, family)
        for label in labels
    ]
    if play:
        fill(rows, evaluation[:1], study.workers)
        fill(rows, evaluation[1:], study.workers, reference=base)
    done = [job[0] for job in evaluation if not rows.missing(job[0], ev, job[3])]
    if TUNED not in done:  # a search without its evaluation yet: its report only
        done = []
    return write_report(
        folder,
        family,
        study,
        bound=bound,
        trials=trials,
        training=seen,
        evaluation={
            label: rows.of(label, ev)
            for label in sorted(done, key=lambda label: label != TUNED)  # tuned: the reference
        },
        missing=[label for label in labels if label not in done],
    )


def add_parser(sub: Any) -> None:
    """Register ``qgdm-bench tune`` on the sub-command parsers of qgdm-bench."""
    tune = sub.add_parser(
        "tune", help="the parameter study of qgdm-g's circuit (Ray Tune + Optuna), resumable"
    )
    tune.add_argument("study", help="study file (campaigns/study.toml)")
    tune.add_argument("--family", default="all", help="comma-separated scenarios of the file")
    tune.add_argument(
        "--report",
        action="store_true",
        help="only write the summaries and figures of what is kept (plays nothing)",
    )
    tune.set_defaults(func=main)


def main(args: Any) -> int:
    """``qgdm-bench tune``: run the families of the study file, print their summaries."""
    import logging

    from qgdm_service.frontend.errors import fail

    try:
        study = read_study(Path(args.study))
        names = [f.scenario for f in study.families]
        wanted = names if args.family == "all" else args.family.split(",")
        unknown = sorted(set(wanted) - set(names))
        if unknown:
            raise StudyError(
                f"unknown family {', '.join(unknown)}; the file has {', '.join(names)}"
            )
    except StudyError as exc:
        return fail("qgdm-bench", "tune", exc)
    if args.report:
        try:
            for family in study.families:
                if family.scenario in wanted:
                    print("\n".join(run_family(study, family, play=False)), flush=True)
        except StudyError as exc:
            return fail("qgdm-bench", "tune", exc)
        return 0
    try:
        import optuna  # noqa: F401
        import ray
    except ModuleNotFoundError as exc:
        return fail("qgdm-bench", "tune", f"{exc.name} is not installed: {TUNE_HINT}")
    ray.init(address="local", num_cpus=study.workers, include_dashboard=False, log_to_driver=False,
             logging_level=logging.WARNING)  # fmt: skip
    try:
        for family in study.families:
            if family.scenario in wanted:
                print("\n".join(run_family(study, family)), flush=True)
    except StudyError as exc:
        return fail("qgdm-bench", "tune", exc)
    finally:
        ray.shutdown()
    return 0
