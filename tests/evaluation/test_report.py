"""The report files: summary.md, summary.csv, the paired tests and the published highway rows."""

import csv

import pytest

from qgdm_service.evaluation.metrics import EpisodeRecord, wilson_interval
from qgdm_service.evaluation.published import PUBLISHED_HIGHWAY
from qgdm_service.evaluation.report import CSV_FILE, MARKDOWN_FILE, report
from qgdm_service.evaluation.store import ResultsStore


def _record(scenario, method, episode, outcome):
    return EpisodeRecord(
        scenario=scenario, method=method, episode=episode, seed=100 + episode, outcome=outcome,
        duration=40.0, decisions=10, mean_speed=20.0, mean_accel=0.0, mean_headway=30.0,
        steps={"dominant": 8, "expected_utility": 2}, maneuvers={"idle": 9, "lane_left": 1},
    )  # fmt: skip


@pytest.fixture
def run_dir(tmp_path):
    store = ResultsStore(tmp_path)
    outcomes = {
        ("merge-2p", "qgdm-g"): ["success"] * 7 + ["collision"],
        ("merge-2p", "mobil"): ["collision"] * 6 + ["success"] * 2,
        ("highway", "qgdm-g"): ["success"] * 3,
        ("highway", "idm-mobil"): ["success"] * 3,
    }
    for (scenario, method), results in outcomes.items():
        for episode, outcome in enumerate(results):
            store.append(_record(scenario, method, episode, outcome))
    return tmp_path


def test_summary_csv_has_rates_intervals_and_the_paired_test(run_dir):
    text, _ = report(run_dir, plots=False)
    with (run_dir / CSV_FILE).open(newline="") as handle:
        rows = {(r["scenario"], r["method"]): r for r in csv.DictReader(handle)}
    mobil = rows[("merge-2p", "mobil")]
    assert (mobil["episodes"], mobil["n_col"]) == ("8", "6")
    low, high = wilson_interval(6, 8)
    assert float(mobil["cr_low"]) == pytest.approx(low) and float(mobil["cr_high"]) == high
    assert float(mobil["dilemma_share"]) == pytest.approx(0.2)
    # collision: mobil alone in episodes 0-5, qgdm-g alone in episode 7: p = 2 (1 + 7) / 2^7
    assert (mobil["col_method_only"], mobil["col_reference_only"]) == ("6", "1")
    assert float(mobil["col_p"]) == pytest.approx(0.125)
    # success: mobil alone in episode 7, qgdm-g alone in episodes 0-5
    assert (mobil["succ_method_only"], mobil["succ_reference_only"]) == ("1", "6")
    assert float(mobil["succ_p"]) == pytest.approx(0.125)
    assert rows[("merge-2p", "qgdm-g")]["reference"] == ""  # the reference is not tested
    assert "exact McNemar" in text and "6/1" in text and "1/6" in text


def test_summary_md_holds_every_table_and_the_published_highway_numbers(run_dir):
    text, _ = report(run_dir, plots=False)
    markdown = (run_dir / MARKDOWN_FILE).read_text()
    assert markdown.count("\n## ") == 3
    assert "| merge-2p | mobil | 8 | 6 | 75.0 [40.9, 92.9] |" in markdown
    paper = PUBLISHED_HIGHWAY["idm-mobil"]
    assert f"| idm-mobil | 3 | 0 \\| {paper.n_col} | 30.00 \\| {paper.headway} |" in markdown
    assert "published" in text and str(PUBLISHED_HIGHWAY["qgdm-g"].duration) in text


def test_no_highway_rows_no_published_table(tmp_path):
    ResultsStore(tmp_path).append(_record("merge-2p", "qgdm-g", 0, "success"))
    text, _ = report(tmp_path, plots=False)
    assert "published" not in text and "McNemar" not in text
