"""The outputs of one family of ``qgdm-bench tune``: ``summary.md`` (the CR bound, the table of
the best circuits, every evaluated method with Wilson 95 % intervals and exact McNemar tests
against the tuned circuit) and two figures, each PNG + SVG: ``search`` (every trial's CR
against SR on the training seeds, with the search's Pareto front and the reference methods on
the same seeds) and ``cr_vs_sr`` / ``cr_sr`` (the evaluation seeds: every method, its Pareto
front, the project's report figures).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import msgspec

from qgdm_bench.tune_space import Family, Study, quantum_override
from qgdm_service.evaluation.metrics import (
    EpisodeRecord,
    exact_mcnemar,
    pareto_front,
    wilson_interval,
)
from qgdm_service.frontend.measures import COLLISION, SUCCESS
from qgdm_service.world.methods import ADAPTIVE_METHODS

SEARCH_STEM = "search"
BEST_ROWS = 8
"""Rows of the best-circuits table (the best by score, then the rest of the training front)."""


def _counts(rows: Sequence[Mapping]) -> tuple[int, int, int]:
    """(episodes, collisions, successes) of ``rows``."""
    return (
        len(rows),
        sum(r["outcome"] == COLLISION for r in rows),
        sum(r["outcome"] == SUCCESS for r in rows),
    )


def rate(k: int, n: int) -> str:
    """``k / n`` in % with its Wilson 95 % interval."""
    low, high = wilson_interval(k, n)
    return f"{100 * k / n:.1f} [{100 * low:.1f}, {100 * high:.1f}]"


def summary(rows: Sequence[tuple[str, Sequence[Mapping]]]) -> list[str]:
    """Markdown: CR / SR with Wilson 95 % intervals per label, McNemar of the first against
    each other on the same seeds."""
    lines = [
        "| method | N | collisions | CR % [95% CI] | successes | SR % [95% CI] |"
        + " collision: only first / only this, p | success: only first / only this, p |",
        "|---|---|---|---|---|---|---|---|",
    ]
    first = rows[0][1]
    for label, group in rows:
        n, col, suc = _counts(group)
        paired = ["", ""]
        if group is not first:
            for i, outcome in enumerate((COLLISION, SUCCESS)):
                mine = [a["outcome"] == outcome for a in first]
                theirs = [b["outcome"] == outcome for b in group]
                only_first = sum(a and not b for a, b in zip(mine, theirs, strict=True))
                only_this = sum(b and not a for a, b in zip(mine, theirs, strict=True))
                p = exact_mcnemar(only_first, only_this)
                paired[i] = f"{only_first} / {only_this}, p = {p:.2g}"
        lines.append(
            f"| {label} | {n} | {col} | {rate(col, n)} | {suc} | {rate(suc, n)} |"
            f" {paired[0]} | {paired[1]} |"
        )
    return lines


def evaluated(evaluation: Mapping[str, Sequence[Mapping]], missing: Sequence[str]) -> list[str]:
    """The evaluation part of the summary: every method against the tuned circuit, against
    qgdm-a where it is evaluated, the methods left out, the shared episodes."""
    shared = {
        label: sum(bool(r.get("shared")) for r in group) for label, group in evaluation.items()
    }
    return [
        "Evaluation seeds (McNemar: against the tuned circuit):",
        "",
        *summary(list(evaluation.items())),
        "",
        *(
            [f"Not played on every evaluation seed (left out): {', '.join(missing)}", ""]
            if missing
            else []
        ),
        *(line for m in evaluation if m in ADAPTIVE_METHODS for line in against(m, evaluation)),
        "Episodes in which the base method never reached step 3 are played once and shared by"
        " every game method (steps 1 and 2 do not depend on the probability source): "
        + ", ".join(f"{label} {k}" for label, k in shared.items() if k),
    ]


def against(label: str, evaluation: Mapping[str, Sequence[Mapping]]) -> list[str]:
    """The evaluation table with ``label`` first: every other method paired against it."""
    rows = [(label, evaluation[label])] + [(m, g) for m, g in evaluation.items() if m != label]
    return [f"{label} against each (McNemar: against {label}):", "", *summary(rows), ""]


def circuit_text(config: Mapping[str, Any], family: Family) -> tuple[str, str, str, str]:
    """A trial's circuit as table cells: gamma, the operators, psi_0, the read-out."""
    quantum = quantum_override(config, family, family.shape)
    operators = ", ".join(
        op["gate"] if "gate" in op else f"U({op['theta']:.3f})" for op in quantum["operators"]
    )
    if quantum["psi0"] == "epd":
        psi0 = "equal superposition"
    else:
        bits = sum(family.qubits)
        psi0 = f"\\|{quantum['psi0'].index(1.0):0{bits}b}⟩"
    return f"{quantum['gamma']:.3f}", operators, psi0, quantum["encoding"]


def training_front(trials: Sequence[Mapping]) -> list[int]:
    """Indices of the trials on the Pareto front of their training (CR, SR)."""
    front = pareto_front({str(i): (t["cr"], t["sr"]) for i, t in enumerate(trials)})
    return sorted(int(i) for i in front)


def best_table(trials: Sequence[Mapping], family: Family, episodes: int) -> list[str]:
    """Markdown: the best trials by score, then the rest of the training Pareto front."""
    front = training_front(trials)
    chosen = list(dict.fromkeys([*range(min(5, len(trials))), *front]))[:BEST_ROWS]
    lines = [
        "| rank | score | training CR % [95% CI] | training SR % [95% CI] | on front | gamma |"
        " operators (ego first) | psi_0 | read-out |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for i in chosen:
        t = trials[i]
        col, suc = round(t["cr"] * episodes), round(t["sr"] * episodes)
        gamma, operators, psi0, encoding = circuit_text(t["config"], family)
        lines.append(
            f"| {i + 1} | {t['score']:.3f} | {rate(col, episodes)} | {rate(suc, episodes)} |"
            f" {'yes' if i in front else ''} | {gamma} | {operators} | {psi0} | {encoding} |"
        )
    return lines


def write_report(
    folder: Path,
    family: Family,
    study: Study,
    *,
    bound: float,
    trials: Sequence[Mapping],
    training: Mapping[str, Sequence[Mapping]],
    evaluation: Mapping[str, Sequence[Mapping]],
    missing: Sequence[str] = (),
) -> list[str]:
    """Write ``summary.md`` and the figures of one family into ``folder``; the summary's lines.

    ``training``: the reference methods' rows on the training seeds; ``evaluation``: every
    label's rows on the evaluation seeds, the tuned circuit first; ``missing``: the labels not
    played on every evaluation seed (named, left out).
    """
    tr, ev = study.training_of(family), study.evaluation_of(family)
    n = len(tr)
    ties = sum(t["score"] == trials[0]["score"] for t in trials)
    text = [
        f"## {family.scenario}: {len(trials)} trials x {n} training episodes"
        f" (seeds {tr.start}-{tr.stop - 1}), evaluation seeds {ev.start}-{ev.stop - 1}",
        "",
        f"training seeds (CR / SR %; the CR bound is {100 * bound:.1f} %, the best of"
        f" {', '.join(study.baselines)}): "
        + ", ".join(
            f"{m} {100 * c / k:.1f} / {100 * s / k:.1f}"
            for m, (k, c, s) in ((m, _counts(g)) for m, g in training.items())
        ),
        "",
        f"{ties} of {len(trials)} trials reach the best score ({trials[0]['score']:.3f});"
        f" {len(training_front(trials))} trials on the training Pareto front.",
        "",
        "Best circuits (training seeds; rank 1 is the one evaluated):",
        "",
        *best_table(trials, family, n),
        "",
        f"tuned = {study.base_method} with params.quantum ="
        f" `{json.dumps(quantum_override(trials[0]['config'], family, family.shape))}`",
        "",
        *(evaluated(evaluation, missing) if evaluation else ["Not evaluated yet."]),
    ]
    (folder / "summary.md").write_text("\n".join(text) + "\n")
    write_figures(folder, family, bound, trials, training, evaluation)
    return text


def write_figures(
    folder: Path,
    family: Family,
    bound: float,
    trials: Sequence[Mapping],
    training: Mapping[str, Sequence[Mapping]],
    evaluation: Mapping[str, Sequence[Mapping]],
) -> list[Path]:
    """The search figure and the report's CR / SR figures of the evaluation; the paths."""
    from qgdm_service.evaluation.frame import records_frame, require
    from qgdm_service.evaluation.metrics import summarise
    from qgdm_service.evaluation.plots import FORMATS, write_plots

    records = [
        msgspec.structs.replace(msgspec.convert(row, EpisodeRecord), method=label)
        for label, group in evaluation.items()
        for row in group
    ]
    written = write_plots(summarise(records_frame(records)), folder) if records else []
    require("matplotlib").use("Agg")
    import matplotlib.pyplot as plt

    with plt.rc_context({"svg.hashsalt": "qgdm-report", "svg.fonttype": "none", "font.size": 9}):
        fig = _search_figure(plt, family, bound, trials, training)
        for fmt in FORMATS:  # SVGs without a date: an unchanged study gives unchanged files
            path = folder / f"{SEARCH_STEM}.{fmt}"
            fig.savefig(path, dpi=150, metadata={"Date": None} if fmt == "svg" else None)
            written.append(path)
        plt.close(fig)
    return written


def _search_figure(
    plt: Any,
    family: Family,
    bound: float,
    trials: Sequence[Mapping],
    training: Mapping[str, Sequence[Mapping]],
) -> Any:
    """Every trial's (CR, SR) on the training seeds, the front of the trials, the references."""
    from qgdm_service.evaluation.plots import MARKERS, STYLE

    fig, ax = plt.subplots(figsize=(6.5, 4.6), layout="constrained")
    ax.scatter([100 * t["cr"] for t in trials], [100 * t["sr"] for t in trials], s=22,
               color="#999999", alpha=0.6, label="trial (circuit)", zorder=2)  # fmt: skip
    points = Counter((100 * t["cr"], 100 * t["sr"]) for t in trials)
    for (x, y), k in points.items():  # circuits that played the training seeds alike
        if k > 1:
            ax.annotate(f"{k} trials", (x, y), xytext=(6, -10), textcoords="offset points",
                        fontsize=7, color="#555555")  # fmt: skip
    front = sorted((100 * trials[i]["cr"], 100 * trials[i]["sr"]) for i in training_front(trials))
    ax.plot(*zip(*front, strict=True), linestyle="--", color="black", linewidth=0.8,
            drawstyle="steps-post", label="Pareto front of the trials", zorder=1)  # fmt: skip
    ax.scatter([100 * trials[0]["cr"]], [100 * trials[0]["sr"]], s=140, facecolor="none",
               edgecolor="#c0392b", linewidth=1.4, label="best (evaluated)", zorder=3)  # fmt: skip
    for k, (method, group) in enumerate(training.items()):
        n, col, suc = _counts(group)
        colour = STYLE.get(method, (f"C{k % 10}", ""))[0]
        ax.scatter([100 * col / n], [100 * suc / n], marker=MARKERS.get(method, "o"), s=48,
                   color=colour, edgecolor="black", linewidth=0.5, label=method,
                   zorder=4)  # fmt: skip
    ax.axvline(100 * bound, color="#548235", linestyle=":", linewidth=1.0,
               label=f"CR bound {100 * bound:.1f} %")  # fmt: skip
    ax.margins(0.12)
    ax.set_xlabel("CR % on the training seeds (lower is better)")
    ax.set_ylabel("SR % on the training seeds (higher is better)")
    ax.grid(linewidth=0.4, alpha=0.5)
    ax.legend(fontsize=7, loc="best", frameon=False)
    n = len(next(iter(training.values())))
    ax.set_title(f"{family.scenario}: {len(trials)} circuits of the search, N = {n} training"
                 " episodes each", fontsize=9)  # fmt: skip
    return fig
