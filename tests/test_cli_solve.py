"""``qgdm solve`` as a user runs it: a real subprocess, JSON in, JSON out, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

QGDM = Path(sys.executable).with_name("qgdm")
CONTRACT_KEYS = {
    "action",
    "action_label",
    "step",
    "dominant",
    "pure_ne",
    "joint_probabilities",
    "expected_utility",
    "leakage",
}
DILEMMA = [[[0.2, 0.6], [0.9, 0.1]], [[0.0, 1.0], [1.0, 0.0]]]  # pure NE (0, 1) and (1, 0)
MERGE_LABELS = [["Merge", "Decelerate"], ["Accelerate", "Decelerate"]]


def run_qgdm(*args: str, stdin: bytes | str = b"") -> subprocess.CompletedProcess[str]:
    data = stdin.encode() if isinstance(stdin, str) else stdin
    proc = subprocess.run(
        [str(QGDM), *args], input=data, capture_output=True, timeout=60, check=False
    )
    return subprocess.CompletedProcess(
        proc.args, proc.returncode, proc.stdout.decode(), proc.stderr.decode()
    )


def assert_one_line_error(proc: subprocess.CompletedProcess[str], fragment: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert lines[0].startswith("qgdm solve: error: ")
    assert fragment in lines[0]


def test_solve_file(tmp_path: Path) -> None:
    game = tmp_path / "game.json"
    game.write_text(json.dumps({"actions": MERGE_LABELS, "payoffs": DILEMMA, "method": "cg-ne"}))
    proc = run_qgdm("solve", str(game))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    out = json.loads(proc.stdout)
    assert set(out) >= CONTRACT_KEYS
    assert set(out) - CONTRACT_KEYS == {"method"}
    assert out == {
        "action": 1,
        "action_label": "Decelerate",
        "step": "expected_utility",
        "method": "cg-ne",
        "dominant": None,
        "pure_ne": [[0, 1], [1, 0]],
        "joint_probabilities": [[0.0, 0.5], [0.5, 0.0]],
        "expected_utility": [0.3, 0.45],
        "leakage": 0.0,
    }


def test_solve_stdin_defaults_to_qgdm_g() -> None:
    proc = run_qgdm("solve", "-", stdin=json.dumps({"payoffs": DILEMMA}))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["method"] == "qgdm-g"
    assert out["joint_probabilities"] == [[1.0, 0.0], [0.0, 0.0]]
    assert (out["action"], out["action_label"], out["step"]) == (0, "a0", "expected_utility")


def test_solve_without_file_argument_reads_stdin() -> None:
    proc = run_qgdm("solve", stdin=json.dumps({"payoffs": DILEMMA, "method": "cg-epd"}))
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["action"] == 1


def test_solve_dominant_step_reports_nulls() -> None:
    pd = [[[3, 0], [5, 1]], [[3, 5], [0, 1]]]
    out = json.loads(run_qgdm("solve", "-", stdin=json.dumps({"payoffs": pd})).stdout)
    assert out["step"] == "dominant" and out["dominant"] == 1 and out["action"] == 1
    assert out["joint_probabilities"] is None and out["expected_utility"] is None


def test_solve_quantum_overrides_and_leakage() -> None:
    three = [
        [[0.1, 0.1, 0.1], [0.0, 0.0, 1.0], [0.9, 0.9, 0.05]],
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
    ]
    binary = json.loads(run_qgdm("solve", stdin=json.dumps({"payoffs": three})).stdout)
    assert binary["leakage"] == pytest.approx(0.4375)
    assert binary["action"] == 0
    request = {"payoffs": three, "quantum": {"encoding": "hamming"}}
    hamming = json.loads(run_qgdm("solve", stdin=json.dumps(request)).stdout)
    assert hamming["leakage"] == pytest.approx(0.0, abs=1e-12)
    assert hamming["action"] == 2


@pytest.mark.parametrize(
    ("stdin", "fragment"),
    [
        ("{not json", "invalid JSON"),
        ("", "invalid JSON"),
        ('{"payoffs": [[[NaN, 0], [0, 1]], [[0, 1], [1, 0]]]}', "NaN"),
        ('{"payoffs": [[[Infinity, 0], [0, 1]], [[0, 1], [1, 0]]]}', "Infinity"),
        ('{"payoffs": [[[1e400, 0], [0, 1]], [[0, 1], [1, 0]]]}', "NaN or infinity"),
        ('{"payoffs": [[0, 1], [1, 0]]}', "payoffs"),
        ('{"payoffs": [[[0, 1], [1]], [[0, 1], [1, 0]]]}', "payoffs"),
        ('{"payoffs": [[[0, 1], [1, 0]], [[0, 1], [1, 0]]], "method": "qgdm-z"}', "method"),
        ('{"payoffs": [[[0, 1], [1, 0]], [[0, 1], [1, 0]]], "method": 3}', "method"),
        ('{"payoffs": [[[0, 1], [1, 0]], [[0, 1], [1, 0]]], "quantum": {"gamma": "x"}}', "gamma"),
        ('{"payoffs": [[[0, 1], [1, 0]], [[0, 1], [1, 0]]], "quantum": {"spin": 1}}', "quantum"),
        ('{"payoffs": [[[0, 1], [1, 0]], [[0, 1], [1, 0]]], "quantum": [1]}', "quantum"),
        (
            '{"payoffs": [[[0, 1], [1, 0]], [[0, 1], [1, 0]]],'
            ' "quantum": {"operators": [{"gate": "W"}, {"gate": "X"}]}}',
            "quantum.operators[0]",
        ),
        ('{"payoffs": [[[0, 1], [1, 0]], [[0, 1], [1, 0]]], "actions": [["a", "b"]]}', "actions"),
        ('{"payoffs": [[[0, 1], [1, 0]], [[0, 1], [1, 0]]], "extra": 1}', "unknown field"),
        ('{"method": "cg-ne"}', "missing field: payoffs"),
        ("[1, 2]", "expected a JSON object"),
        ("[" * 100_000 + "]" * 100_000, ""),  # nesting deeper than the parser recursion
    ],
)
def test_invalid_input_is_one_line_exit_2(stdin: str, fragment: str) -> None:
    assert_one_line_error(run_qgdm("solve", "-", stdin=stdin), fragment)


def test_invalid_utf8_is_one_line_exit_2() -> None:
    assert_one_line_error(run_qgdm("solve", "-", stdin=b'{"payoffs": "\xff\xfe"}'), "invalid JSON")


def test_missing_file_is_one_line_exit_2(tmp_path: Path) -> None:
    missing = tmp_path / "absent.json"
    assert_one_line_error(run_qgdm("solve", str(missing)), f"cannot read {missing}")


def test_directory_is_one_line_exit_2(tmp_path: Path) -> None:
    assert_one_line_error(run_qgdm("solve", str(tmp_path)), "cannot read")
