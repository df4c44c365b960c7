"""qgdm-bench against a real ``qgdm serve`` on 127.0.0.1: same records as in-process."""

from pathlib import Path

from clients.cli import main
from qgdm_service.evaluation.store import ResultsStore

ROOT = Path(__file__).resolve().parents[2]


def test_a_run_through_the_service_matches_the_in_process_run(tmp_path, served):
    endpoint, namespace = served
    common = ["run", "--scenario", "roundabout-3p,merge-3p", "--method", "qgdm-u,mobil",
              "--episodes", "2", "--seed", "21"]  # fmt: skip
    remote = [*common, "--connect", endpoint, "--namespace", namespace, "--timeout", "2"]
    assert main([*remote, "--out", str(tmp_path / "remote")]) == 0
    assert main([*common, "--in-process", "--out", str(tmp_path / "local")]) == 0

    def rows(run):
        return {
            r.key(): (r.outcome, r.duration, r.decisions, r.steps, r.maneuvers, r.mean_speed)
            for r in ResultsStore(run).records()
        }

    remote_rows = rows(tmp_path / "remote")
    assert len(remote_rows) == 8
    assert remote_rows == rows(tmp_path / "local")
    assert all(r.fallbacks == 0 for r in ResultsStore(tmp_path / "remote").records())


def test_serve_starts_a_replica_for_the_run_and_stops_it(tmp_path, capsys):
    args = ["run", "--scenario", "merge-2p", "--method", "cg-ms", "--episodes", "2",
            "--seed", "5", "--serve", "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    records = ResultsStore(tmp_path).records()
    assert len(records) == 2 and all(r.fallbacks == 0 and r.decisions > 0 for r in records)
    assert "started qgdm serve on tcp/127.0.0.1:" in capsys.readouterr().err
