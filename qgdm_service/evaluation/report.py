"""The report of a run: outcome, driving, lane-change and decision tables, paired tests against
qgdm-g, the published highway numbers beside ours, as text, Markdown (``summary.md``) and CSV
(``summary.csv``), and the figures of :mod:`~qgdm_service.evaluation.plots`. Tables drop their
constant columns and fit the page (:mod:`~qgdm_service.evaluation.tables`); a front end adds its
own tables (e.g. the co-simulation's network figures) through ``report(..., sections=...)``.
Lines of the store that could not be read come first, as warnings: the numbers below them leave
those episodes out."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

from qgdm_service.evaluation.frame import load_results
from qgdm_service.evaluation.metrics import (
    REFERENCE_METHOD,
    Comparison,
    Paired,
    Summary,
    compare,
    method_rank,
    pareto_front,
    summarise,
)
from qgdm_service.evaluation.plots import RATES_STEM, write_plots
from qgdm_service.evaluation.published import PUBLISHED_HIGHWAY, SOURCE
from qgdm_service.evaluation.store import DAMAGED_FILE, ResultsStore
from qgdm_service.evaluation.tables import Table, as_markdown, as_text, layout

MARKDOWN_FILE = "summary.md"
CSV_FILE = "summary.csv"
PLOT_FILE = f"{RATES_STEM}.png"
HIGHWAY = "highway"
MAX_WARNINGS = 10
"""Damaged lines listed one by one; beyond that, how many more."""
SR_PAPER = "SR_paper"
"""SR as the paper counts it: no collision and not stuck (a timeout is no failure)."""


def _rate(value: float, ci: tuple[float, float]) -> str:
    return f"{100 * value:.1f} [{100 * ci[0]:.1f}, {100 * ci[1]:.1f}]"


def _optional(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _ordered(summaries: Sequence[Summary]) -> list[Summary]:
    """Scenario by name, then the paper's method order (qgdm-g first)."""
    return sorted(summaries, key=lambda s: (s.scenario, method_rank(s.method)))


def pareto_fronts(summaries: Sequence[Summary]) -> dict[str, set[str]]:
    """Scenario -> the methods on its (CR, SR) Pareto front."""
    points: dict[str, dict[str, tuple[float, float]]] = {}
    for s in summaries:
        points.setdefault(s.scenario, {})[s.method] = (s.cr, s.sr)
    return {scenario: pareto_front(cell) for scenario, cell in points.items()}


def _table(title: str, header: list[str], rows: list[list[str]], **options) -> Table:
    return Table(title, ["scenario", "method", *header], rows, **options)


def outcome_table(summaries: Sequence[Summary]) -> Table:
    """CR, SR and SR_paper with Wilson intervals; the Pareto front of each scenario in a note."""
    ordered = _ordered(summaries)
    rows = [
        [s.scenario, s.method, str(s.episodes), _rate(s.cr, s.cr_ci), _rate(s.sr, s.sr_ci),
         _rate(s.sr_paper, s.sr_paper_ci)]
        for s in ordered
    ]  # fmt: skip
    fronts = [
        f"{scenario}: " + ", ".join(sorted(front, key=method_rank))
        for scenario, front in sorted(pareto_fronts(summaries).items())
    ]
    notes = (
        f"{SR_PAPER}: no collision and not stuck (the paper's count; a timeout is no failure).",
        "Pareto front (no other method has a CR as low and an SR as high): " + "; ".join(fronts),
    )
    header = ["N", "CR % [95% CI]", "SR % [95% CI]", f"{SR_PAPER} % [95% CI]"]
    title = "Outcomes per scenario and method (95 % Wilson intervals)"
    return _table(title, header, rows, keep=frozenset(header), notes=notes)  # the results


def driving_table(summaries: Sequence[Summary]) -> Table:
    """Outcome counts and the paper's driving metrics (means over episodes)."""
    rows = [
        [s.scenario, s.method, str(s.n_col), str(s.stuck), str(s.timeout), _optional(s.headway, 1),
         f"{s.speed:.2f}", f"{s.accel:+.3f}", f"{s.duration:.1f}"]
        for s in _ordered(summaries)
    ]  # fmt: skip
    header = ["n_col", "stuck", "tmout", "HD m", "v m/s", "a m/s2", "t s"]
    return _table("Outcome counts and driving (means over episodes)", header, rows)


def lane_table(summaries: Sequence[Summary]) -> Table:
    """Lane-left / lane-right / keep-lane decisions: shares of all decisions and per minute."""
    rows = [
        [s.scenario, s.method, f"{100 * s.cll:.2f}", f"{100 * s.clr:.2f}", f"{100 * s.kl:.2f}",
         f"{s.left_per_min:.2f}", f"{s.right_per_min:.2f}", f"{s.keep_per_min:.1f}"]
        for s in _ordered(summaries)
    ]  # fmt: skip
    header = ["CLL%", "CLR%", "KL%", "left/min", "right/min", "keep/min"]
    title = "Lane changes: share of decisions (%) and per simulated minute"
    return _table(title, header, rows)


def decision_table(summaries: Sequence[Summary]) -> Table:
    """How decisions were taken: dilemmas (step 3), fallbacks, round-trip time (of the played
    episodes), how many episodes are copies of another method's row."""
    sharing = any(s.shared for s in summaries)  # else no column: no run shared episodes
    rows = [
        [s.scenario, s.method, str(s.decisions), f"{100 * s.eu_decisions:.1f}",
         f"{100 * s.eu_episodes:.0f}", str(s.fallbacks), f"{s.decision_ms:.2f}",
         *([str(s.shared)] if sharing else [])]
        for s in _ordered(summaries)
    ]  # fmt: skip
    header = ["decisions", "dilemma%", "EU-ep%", "fallbacks", "ms/dec", *(["shared"] * sharing)]
    title = "Decisions: dilemma% of decisions at step 3, EU-ep% of episodes with one"
    notes = (
        "shared: episodes copied from another game method's row, the same episode (it never"
        " reached step 3 there, where alone the methods differ); ms/dec counts the played"
        " episodes only, every other number all of them.",
    )
    return _table(title, header, rows, notes=notes if sharing else ())


def _pair(p: Paired) -> str:
    return f"{p.method_only}/{p.reference_only} ({p.p_value:.3g})"


def paired_table(comparisons: Sequence[Comparison]) -> Table:
    """Exact McNemar tests against the reference on collision, success and the paper's success:
    discordant pairs (only the method / only the reference had the outcome) and p-value."""
    ordered = sorted(comparisons, key=lambda c: (c.scenario, method_rank(c.method)))
    rows = [
        [c.scenario, c.method, str(c.collision.pairs), _pair(c.collision), _pair(c.success),
         _pair(c.success_paper)]
        for c in ordered
    ]  # fmt: skip
    header = ["pairs", "CR m/ref (p)", "SR m/ref (p)", f"{SR_PAPER} m/ref (p)"]
    title = f"Paired against {REFERENCE_METHOD} on the same seeds (exact McNemar, two-sided)"
    note = (
        "m/ref: pairs where only the method / only the reference collided (CR), succeeded (SR),"
        f" succeeded as the paper counts it ({SR_PAPER}); p: the test's p-value."
    )
    return _table(title, header, rows, keep=frozenset(header), notes=(note,))


_PUBLISHED_COLUMNS = (
    ("n_col", "n_col", "{:d}"), ("headway", "HD m", "{:.2f}"), ("speed", "v m/s", "{:.2f}"),
    ("accel", "a m/s2", "{:+.3f}"), ("duration", "t s", "{:.1f}"), ("cll", "CLL%", "{:.2f}"),
    ("clr", "CLR%", "{:.2f}"), ("kl", "KL%", "{:.2f}"),
)  # fmt: skip
"""Summary field, column, format of our value; the paper's value is printed as published."""


def published_table(summaries: Sequence[Summary]) -> Table | None:
    """Our highway rows beside the paper's, one column each; None without highway rows."""
    ours = [s for s in _ordered(summaries) if s.scenario == HIGHWAY]
    if not ours:
        return None
    header = ["method", "N"]
    for _, name, _ in _PUBLISHED_COLUMNS:
        header += [name, "paper"]
    rows = []
    for s in ours:
        paper = PUBLISHED_HIGHWAY.get(s.method)
        cells = [s.method, str(s.episodes)]
        for field, _, form in _PUBLISHED_COLUMNS:
            value = getattr(s, field)
            scale = 100 if field in ("cll", "clr", "kl") else 1
            cells.append("-" if value is None else form.format(scale * value))
            cells.append(str(getattr(paper, field)) if paper else "-")
        rows.append(cells)
    title = f"Highway: ours beside the published numbers ({SOURCE})"
    return Table(title, header, rows, keep=frozenset(header), bundle=2)


def tables(summaries: Sequence[Summary], comparisons: Sequence[Comparison]) -> list[Table]:
    """Every table of the report, before layout."""
    found = [outcome_table(summaries), driving_table(summaries), lane_table(summaries),
             decision_table(summaries)]  # fmt: skip
    if comparisons:
        found.append(paired_table(comparisons))
    published = published_table(summaries)
    if published is not None:
        found.append(published)
    return found


def write_csv(summaries: Sequence[Summary], comparisons: Sequence[Comparison], path: Path) -> None:
    """One row per scenario x method: every summary metric, the Pareto flag, the paired tests."""
    by_group = {(c.scenario, c.method): c for c in comparisons}
    fronts = pareto_fronts(summaries)
    header = [
        "scenario", "method", "episodes", "n_col", "cr", "cr_low", "cr_high", "sr", "sr_low",
        "sr_high", "sr_paper", "sr_paper_low", "sr_paper_high", "pareto", "stuck", "timeout",
        "headway", "speed", "accel", "duration", "decisions", "cll", "clr", "kl",
        "left_per_min", "right_per_min", "keep_per_min", "dilemma_share", "eu_episodes",
        "fallbacks", "decision_ms", "shared", "reference", "pairs", "col_method_only",
        "col_reference_only", "col_p", "succ_method_only", "succ_reference_only", "succ_p",
        "sr_paper_method_only", "sr_paper_reference_only", "sr_paper_p",
    ]  # fmt: skip
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(header)
        for s in _ordered(summaries):
            c = by_group.get((s.scenario, s.method))
            paired = (
                [c.reference, c.collision.pairs,
                 *(value for p in (c.collision, c.success, c.success_paper)
                   for value in (p.method_only, p.reference_only, p.p_value))]
                if c else [""] * 11
            )  # fmt: skip
            writer.writerow([
                s.scenario, s.method, s.episodes, s.n_col, s.cr, *s.cr_ci, s.sr, *s.sr_ci,
                s.sr_paper, *s.sr_paper_ci, int(s.method in fronts[s.scenario]), s.stuck,
                s.timeout, "" if s.headway is None else s.headway, s.speed, s.accel, s.duration,
                s.decisions, s.cll, s.clr, s.kl, s.left_per_min, s.right_per_min,
                s.keep_per_min, s.eu_decisions, s.eu_episodes, s.fallbacks, s.decision_ms,
                s.shared, *paired,
            ])  # fmt: skip


def warnings(problems: list[str], set_aside: int) -> list[str]:
    """One line per damaged line (at most MAX_WARNINGS), and one for lines set aside earlier."""
    lines = [f"warning: {problem} (line not read)" for problem in problems[:MAX_WARNINGS]]
    if len(problems) > MAX_WARNINGS:
        lines.append(f"warning: ... and {len(problems) - MAX_WARNINGS} more damaged line(s)")
    if problems:
        lines.append("warning: a resumed run plays the episodes of damaged lines again")
    if set_aside:
        lines.append(
            f"warning: {set_aside} damaged line(s) were set aside in {DAMAGED_FILE} by an"
            " earlier run, which played their episodes again"
        )
    return lines


def report(
    run_dir: str | Path, plots: bool = True, sections: Sequence[Table] = ()
) -> tuple[str, list[Summary]]:
    """Summarise a run directory: the report text; writes summary.md, summary.csv (and the
    figures). ``sections``: a front end's own tables, printed after the shared ones.

    FileNotFoundError without a readable episode; StoreError (an OSError) for a store that
    cannot be read; MissingExtra (an ImportError) without pandas / matplotlib.
    """
    store = ResultsStore(run_dir)
    frame = load_results(run_dir)
    notes = warnings(frame.attrs["problems"], store.set_aside_count())
    if frame.empty:
        raise FileNotFoundError(" ".join([f"no episodes stored in {store.path}", *notes[:1]]))
    summaries = summarise(frame)
    comparisons = compare(frame)
    laid_out = [part for table in [*tables(summaries, comparisons), *sections]
                for part in layout(table)]  # fmt: skip
    text = "\n\n".join(as_text(table) for table in laid_out)
    markdown = "\n\n".join(as_markdown(table) for table in laid_out)
    if notes:
        text = "\n".join(notes) + "\n\n" + text
        markdown = "## Warnings\n\n" + "".join(f"- {n}\n" for n in notes) + "\n" + markdown
    (store.run_dir / MARKDOWN_FILE).write_text(f"# Results of {store.run_dir.name}\n\n{markdown}\n")
    write_csv(summaries, comparisons, store.run_dir / CSV_FILE)
    if plots:
        write_plots(summaries, store.run_dir)
    return text, summaries
