"""The summary table of a run (one row per scenario x method) and its plots (matplotlib Agg)."""

from __future__ import annotations

from pathlib import Path

import msgspec

from qgdm_service.evaluation.metrics import Summary, summarise
from qgdm_service.evaluation.store import ResultsStore

SUMMARY_FILE = "summary.json"
PLOT_FILE = "cr_sr.png"

_COLUMNS = (
    ("scenario", 13), ("method", 9), ("N", 5), ("n_col", 5), ("CR [95% CI]", 20),
    ("SR [95% CI]", 20), ("stuck", 5), ("tmout", 5), ("HD m", 6), ("v m/s", 6), ("a m/s2", 7),
    ("t s", 6), ("CLL%", 5), ("CLR%", 5), ("KL%", 5), ("EU-ep%", 6), ("ms/dec", 6),
)  # fmt: skip


def _rate(value: float, ci: tuple[float, float]) -> str:
    return f"{100 * value:5.1f} [{100 * ci[0]:4.1f},{100 * ci[1]:5.1f}]"


def _row(s: Summary) -> list[str]:
    headway = "-" if s.headway is None else f"{s.headway:.1f}"
    return [
        s.scenario, s.method, str(s.episodes), str(s.n_col), _rate(s.cr, s.cr_ci),
        _rate(s.sr, s.sr_ci), str(s.stuck), str(s.timeout), headway, f"{s.speed:.2f}",
        f"{s.accel:+.3f}", f"{s.duration:.1f}", f"{100 * s.cll:.1f}", f"{100 * s.clr:.1f}",
        f"{100 * s.kl:.1f}", f"{100 * s.eu_episodes:.0f}", f"{s.decision_ms:.2f}",
    ]  # fmt: skip


def format_table(summaries: list[Summary]) -> str:
    """The summaries as a fixed-width text table, one row per scenario x method."""
    lines = ["  ".join(name.rjust(width) for name, width in _COLUMNS)]
    for summary in sorted(summaries, key=lambda s: (s.scenario, s.method)):
        cells = _row(summary)
        lines.append("  ".join(c.rjust(w) for c, (_, w) in zip(cells, _COLUMNS, strict=True)))
    return "\n".join(lines)


def plot(summaries: list[Summary], path: Path) -> None:
    """Bar charts of CR and SR per scenario and method, with Wilson 95 % error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    scenarios = sorted({s.scenario for s in summaries})
    methods = sorted({s.method for s in summaries})
    by_key = {(s.scenario, s.method): s for s in summaries}
    fig, axes = plt.subplots(1, 2, figsize=(max(8, 1.6 * len(scenarios) * 2), 4), sharey=True)
    width = 0.8 / max(len(methods), 1)
    x = np.arange(len(scenarios))
    for ax, name in zip(axes, ("cr", "sr"), strict=True):
        for k, method in enumerate(methods):
            values, low, high = [], [], []
            for scenario in scenarios:
                s = by_key.get((scenario, method))
                value = getattr(s, name) if s else np.nan
                ci = getattr(s, f"{name}_ci") if s else (np.nan, np.nan)
                values.append(100 * value)
                low.append(100 * max(value - ci[0], 0.0))
                high.append(100 * max(ci[1] - value, 0.0))
            ax.bar(x + k * width, values, width, yerr=[low, high], capsize=2, label=method)
        ax.set_xticks(x + 0.4 - width / 2, scenarios, rotation=20)
        ax.set_title({"cr": "collision rate %", "sr": "success rate %"}[name])
        ax.set_ylim(0, 100)
    axes[1].legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def report(run_dir: str | Path, plots: bool = True) -> tuple[str, list[Summary]]:
    """Summarise a run directory: the table text; writes summary.json (and the plot)."""
    store = ResultsStore(run_dir)
    summaries = summarise(store.records())
    if not summaries:
        raise FileNotFoundError(f"no episodes stored in {store.path}")
    (store.run_dir / SUMMARY_FILE).write_bytes(msgspec.json.format(msgspec.json.encode(summaries)))
    if plots:
        plot(summaries, store.run_dir / PLOT_FILE)
    return format_table(summaries), summaries
