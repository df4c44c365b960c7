"""`qgdm-bench`: the highway-env benchmark of the decision methods (run | report | scenarios)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from qgdm_service.frontend.errors import fail

if TYPE_CHECKING:
    from qgdm_bench.highway.episode import RunSettings
    from qgdm_service.frontend.campaign import Campaign, CampaignPlay
    from qgdm_service.frontend.executor import LocalExecutor
    from qgdm_service.frontend.ray_executor import RayExecutor
    from qgdm_service.frontend.service import ServiceOptions

PROG = "qgdm-bench"
_BENCH_MODULES = ("highway_env", "gymnasium", "matplotlib", "pandas", "PIL")
_INSTALL_HINT = "pip install 'qgdm-service[bench]' (highway-env, matplotlib, Pillow)"


def _names(text: str, known: Sequence[str], what: str) -> tuple[str, ...]:
    """A comma-separated list checked against ``known`` (``all`` = every one)."""
    names = tuple(known) if text == "all" else tuple(n.strip() for n in text.split(",") if n)
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise ValueError(
            f"unknown {what} {', '.join(unknown) or text!r}; known: {', '.join(known)}"
        )
    return names


def _settings(args: argparse.Namespace) -> RunSettings:
    """The run settings of parsed ``run`` options (ValueError if they cannot run)."""
    from qgdm_bench.highway.episode import RunSettings
    from qgdm_bench.highway.scenarios import SCENARIOS
    from qgdm_service.world.schema import METHODS

    return RunSettings(
        scenarios=_names(args.scenario, tuple(SCENARIOS), "scenario"),
        methods=_names(args.method, METHODS, "method"),
        episodes=args.episodes,
        seed=args.seed,
        simulation_frequency=args.sim_hz,
        policy_frequency=args.policy_hz,
        time_limit=args.time_limit,
        lockstep=args.lockstep,
    )


def _run(args: argparse.Namespace) -> int:
    from qgdm_service.frontend.executor_options import (
        ExecutorError,
        ExecutorOptions,
        open_executor,
    )
    from qgdm_service.frontend.service import ServiceOptions

    try:
        settings = _settings(args)
        service = ServiceOptions.from_args(args)
        options = ExecutorOptions.from_args(args)
    except ValueError as exc:
        return fail(PROG, "run", exc)
    try:
        with open_executor(options, _say) as executor:
            return _play(settings, service, executor, args.out, args.quiet, args.share_settled)
    except ExecutorError as exc:
        return fail(PROG, "run", exc)


def campaign_plan(campaign: Campaign) -> list[CampaignPlay[RunSettings]]:
    """The runs of ``campaign``, each ``[[run]]`` table read as ``qgdm-bench run`` options
    (lists comma-separated); ValueError naming the table if one cannot run."""
    from qgdm_service.frontend.campaign import CampaignPlay, option_argv
    from qgdm_service.frontend.service import ServiceOptions

    parser = build_parser()
    plays = []
    for number, run in enumerate(campaign.runs, 1):
        argv = ["run", *option_argv(run.options), "--out", str(run.folder)]
        try:
            args = parser.parse_args(argv)
        except SystemExit:  # argparse has said why on stderr
            raise ValueError(
                f"{campaign.path}: [[run]] {number} is not a qgdm-bench run: {' '.join(argv)}"
            ) from None
        try:
            play = CampaignPlay(_settings(args), ServiceOptions.from_args(args), run.folder,
                                args.quiet, args.share_settled)  # fmt: skip
        except ValueError as exc:
            raise ValueError(f"{campaign.path}: [[run]] {number}: {exc}") from None
        plays.append(play)
    return plays


def run_campaign(campaign: Campaign) -> int:
    """``qgdm campaign FILE`` of a qgdm-bench campaign: every run (resumable) on one executor,
    then the report of each results folder."""
    from qgdm_service.frontend.executor_options import ExecutorError, open_executor

    try:
        plays = campaign_plan(campaign)
        with open_executor(campaign.executor, _say) as executor:
            for play in plays:
                code = _play(play.settings, play.service, executor, str(play.out), play.quiet,
                             play.share_settled)  # fmt: skip
                if code:
                    return code
    except ValueError as exc:
        return fail(PROG, "campaign", exc)
    except ExecutorError as exc:
        return fail(PROG, "campaign", exc)
    except ModuleNotFoundError as exc:
        return _missing(exc, "campaign")
    if campaign.report:
        for folder in campaign.folders():
            report = argparse.Namespace(run=str(folder), no_plots=not campaign.plots)
            code = _guarded(_report, report)
            if code:
                return code
    return 0


def _say(line: str) -> None:
    """A notice of the run on stderr (stdout carries the results)."""
    print(f"{PROG} run: {line}", file=sys.stderr, flush=True)


def _play(
    settings: RunSettings,
    service: ServiceOptions,
    executor: LocalExecutor | RayExecutor,
    out: str,
    quiet: bool = False,
    share_settled: bool = False,
) -> int:
    """Play the pending episodes of ``settings`` into the store at ``out`` (``share_settled``:
    copy the game methods' episodes qgdm-g settled before step 3, see --share-settled)."""
    from qgdm_bench.highway.episode import make_player
    from qgdm_service.evaluation.store import ResultsStore
    from qgdm_service.frontend.driver import play_run

    store = ResultsStore(out)
    stream = None if quiet else sys.stderr
    code = play_run(PROG, store, settings, service, make_player, executor, stream,
                    share_settled=share_settled, lockstep=settings.lockstep)  # fmt: skip
    if code == 0:
        print(f"results: {store.path}")
    return code


def _report(args: argparse.Namespace) -> int:
    from qgdm_service.evaluation.report import report

    try:
        table, _ = report(args.run, plots=not args.no_plots)
    except (FileNotFoundError, OSError) as exc:
        return fail(PROG, "report", exc)
    print(table)
    return 0


def _replay(args: argparse.Namespace) -> int:
    from qgdm_bench.highway.replay import ReplayError, replay, video_writer

    try:
        write = video_writer(args.out)
        done = replay(Path(args.run), args.scenario, args.method, args.episode)
        write(done.frames, done.fps)
    except (ReplayError, OSError, ValueError) as exc:
        return fail(PROG, "replay", exc)
    record, what = done.record, f"{args.scenario} / {args.method} / episode {args.episode}"
    print(f"{what} (seed {record.seed}): {record.outcome} after {record.duration:g} s,"
          f" {record.decisions} decisions; {len(done.frames)} frames in {args.out}")  # fmt: skip
    if done.differences:
        changes = "; ".join(
            f"{k}: stored {a!r}, now {b!r}" for k, (a, b) in done.differences.items()
        )
        hint = " (its decisions include fallbacks)" if done.stored.fallbacks else ""
        return fail(PROG, "replay", f"the replay differs from the stored row{hint}: {changes}")
    print(f"same outcome as stored ({done.stored.outcome}), and every other column the same")
    return 0


def _scenarios(_args: argparse.Namespace) -> int:
    from qgdm_bench import GYM_IDS
    from qgdm_bench.highway.scenarios import SCENARIOS

    gym_ids = {scenario: gym_id for gym_id, scenario in GYM_IDS.items()}
    for name, (cls, ivs) in SCENARIOS.items():
        others = f"{ivs} random IV(s)" if ivs else "IDM + MOBIL traffic"
        limit = f"time limit {cls.TIME_LIMIT:.0f} s"
        print(f"{name:14s} {cls.SCENARIO:10s} {others:20s} {limit:18s} {gym_ids[name]}")
    return 0


DESCRIPTION = """\
The highway-env benchmark of the QGDM decision methods: the paper's merge, roundabout and
highway scenarios, every method on the same episodes (episode i of a run with --seed S has
seed S + i: same set-up, same irrational-vehicle draws).

  qgdm-bench run --scenario merge-2p --method qgdm-g,cg-ms --episodes 20 --out results/try
  qgdm-bench report results/try
  qgdm-bench replay results/try --scenario merge-2p --method qgdm-g --episode 3 --out ep.gif

The scenarios are also Gymnasium environments: import qgdm_bench, then
gymnasium.make("qgdm/merge-2p-v0") (one per scenario).
"""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of qgdm-bench."""
    from qgdm_bench import SCENARIO_NAMES
    from qgdm_bench.adapt import add_parser as add_adapt_parser
    from qgdm_bench.tune import add_parser as add_tune_parser
    from qgdm_service.cli import command_line
    from qgdm_service.frontend.executor_options import add_executor_options
    from qgdm_service.frontend.service import add_service_options
    from qgdm_service.world.schema import METHODS

    parser = command_line(PROG, DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    scenarios, methods = ", ".join(SCENARIO_NAMES), ", ".join(METHODS)
    run = sub.add_parser(
        "run",
        help="play episodes into a results directory (resumable)",
        description="Play every (scenario, method, episode) not stored yet into the run "
        "directory, one row per episode in episodes.csv; a re-run resumes where it stopped.",
    )
    run.add_argument(
        "--scenario", default="all", metavar="NAMES",
        help=f"comma-separated scenarios, or all: {scenarios}",
    )  # fmt: skip
    run.add_argument(
        "--method",
        default="all",
        metavar="NAMES",
        help=f"comma-separated methods, or all: {methods}",
    )
    default_episodes = 10
    run.add_argument(
        "--episodes", type=int, default=default_episodes, metavar="N",
        help=f"episodes per scenario x method (default: {default_episodes}: with --scenario all"
        f" and --method all, {len(SCENARIO_NAMES) * len(METHODS) * default_episodes} episodes)",
    )  # fmt: skip
    run.add_argument("--seed", type=int, default=0, help="episode i uses seed SEED + i")
    run.add_argument("--out", required=True, metavar="DIR", help="run directory, e.g. results/try")
    add_service_options(run)
    add_executor_options(run)
    run.add_argument(
        "--sim-hz", type=int, default=None, metavar="HZ",
        help="simulation frequency, Hz (default: 10; a multiple of --policy-hz)",
    )  # fmt: skip
    run.add_argument(
        "--policy-hz", type=int, default=None, metavar="HZ",
        help="decision frequency, Hz (default: 2)",
    )  # fmt: skip
    run.add_argument(
        "--time-limit", type=float, default=None, metavar="S",
        help="simulated seconds an episode may last, then it ends as a timeout (default: each"
        " scenario's own, see qgdm-bench scenarios); part of the run's identity",
    )  # fmt: skip
    run.add_argument(
        "--lockstep", type=int, default=1, metavar="K",
        help="episodes each worker plays side by side (default 1): their states go to the"
        " service in batch messages, so one round trip serves many decisions, and half of them"
        " simulate while the service decides the other half; the rows are the same whatever K"
        " is (not part of the run's identity)",
    )  # fmt: skip
    run.add_argument("--quiet", action="store_true", help="no count and progress lines")
    run.add_argument(
        "--share-settled", action="store_true",
        help="play qgdm-g first (else the first game method listed), then copy its row, marked"
        " in the column shared, for every other game method but cor-mp on the episodes where it"
        " never reached step 3 (steps 1 and 2 are the same for all: the same episode, exactly);"
        " not part of the run's identity",
    )  # fmt: skip
    run.set_defaults(func=_run)
    rep = sub.add_parser(
        "report", help="print the report of a run; write summary.md, summary.csv and cr_sr.png"
    )
    rep.add_argument("run", metavar="DIR", help="run directory")
    rep.add_argument("--no-plots", action="store_true", help="skip the matplotlib plots")
    rep.set_defaults(func=_report)
    replay = sub.add_parser(
        "replay",
        help="re-play one stored episode, check its outcome, write it as a GIF or MP4",
        description="Play one stored episode again from its seed (the run's frequencies, "
        "in-process decisions), check that it ends as its stored row says, and write "
        "highway-env's top view, one frame per decision step.",
    )
    replay.add_argument("run", metavar="DIR", help="run directory")
    replay.add_argument("--scenario", required=True, help=f"one of: {scenarios}")
    replay.add_argument("--method", required=True, help=f"one of: {methods}")
    replay.add_argument("--episode", type=int, required=True, metavar="I", help="episode number")
    replay.add_argument(
        "--out", type=Path, required=True, metavar="FILE",
        help="ep.gif (Pillow), or ep.mp4 (needs imageio with ffmpeg)",
    )  # fmt: skip
    replay.set_defaults(func=_replay)
    sc = sub.add_parser("scenarios", help="list the scenarios and their Gymnasium ids")
    sc.set_defaults(func=_scenarios)
    add_tune_parser(sub)
    add_adapt_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``qgdm-bench`` console script."""
    args = build_parser().parse_args(argv)
    return _guarded(args.func, args)


def _guarded(command: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """``command(args)``, a missing highway-env / report module told with the install hint."""
    try:
        return command(args)
    except ModuleNotFoundError as exc:
        return _missing(exc, getattr(args, "command", "report"))


def _missing(exc: ModuleNotFoundError, command: str) -> int:
    """The install hint of a missing bench module (any other missing module is raised)."""
    if exc.name not in _BENCH_MODULES:
        raise exc
    return fail(PROG, command, f"{exc.name} is not installed: {_INSTALL_HINT}")


if __name__ == "__main__":
    sys.exit(main())
