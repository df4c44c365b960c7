"""``qgdm-bench replay``: one stored episode played again, checked against its row, filmed."""

import json

import numpy as np
import pytest
from PIL import Image

from qgdm_bench.cli import main


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A run of two roundabout-3p episodes (qgdm-g, seed 4)."""
    out = tmp_path_factory.mktemp("run") / "run"
    args = ["run", "--in-process", "--scenario", "roundabout-3p", "--method", "qgdm-g",
            "--episodes", "2", "--seed", "4", "--quiet", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    return out


def _replay(run_dir, out, episode=1):
    return main(["replay", str(run_dir), "--scenario", "roundabout-3p", "--method", "qgdm-g",
                 "--episode", str(episode), "--out", str(out)])  # fmt: skip


def test_a_replayed_episode_ends_as_stored_and_is_written_as_a_gif(run_dir, tmp_path, capsys):
    out = tmp_path / "ep.gif"
    assert _replay(run_dir, out) == 0
    said = capsys.readouterr().out
    assert "roundabout-3p / qgdm-g / episode 1 (seed 5)" in said
    assert "same outcome as stored" in said
    with Image.open(out) as gif:
        assert gif.n_frames >= 3 and gif.info["duration"] == 500  # one frame per decision step
        gif.seek(gif.n_frames // 2)
        frame = np.asarray(gif.convert("RGB"))
    assert frame.shape == (600, 600, 3) and frame.std() > 10  # not a black frame


def test_a_replay_that_differs_from_its_row_is_an_error(run_dir, tmp_path, capsys):
    settings = json.loads((run_dir / "run.json").read_text())
    changed = tmp_path / "changed"
    changed.mkdir()
    (changed / "episodes.csv").write_bytes((run_dir / "episodes.csv").read_bytes())
    settings["identity"]["policy_frequency"] = 5  # not the frequency the rows were played at
    (changed / "run.json").write_text(json.dumps(settings))
    assert _replay(changed, tmp_path / "ep.gif") == 2
    err = capsys.readouterr().err
    assert err.startswith("qgdm-bench replay: error: the replay differs from the stored row")
    assert "decisions: stored" in err
    assert (tmp_path / "ep.gif").is_file()  # today's episode is still written, to look at


@pytest.mark.parametrize(
    ("episode", "name", "message"),
    [
        (7, "ep.gif", "holds no row of roundabout-3p / qgdm-g / episode 7"),
        (1, "ep.avi", "--out must end in .gif or .mp4"),
    ],
)
def test_what_cannot_be_replayed_is_one_readable_line(run_dir, tmp_path, capsys, episode, name,
                                                      message):  # fmt: skip
    assert _replay(run_dir, tmp_path / name, episode) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_a_run_with_its_own_time_limit_is_replayed_with_it(tmp_path, capsys):
    out = tmp_path / "short"
    args = ["run", "--in-process", "--scenario", "roundabout-3p", "--method", "qgdm-g",
            "--episodes", "1", "--seed", "4", "--time-limit", "4",
            "--quiet", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    assert "timeout" in (out / "episodes.csv").read_text()  # ended by the 4 s limit, not at 30 s
    assert main(["replay", str(out), "--scenario", "roundabout-3p", "--method", "qgdm-g",
                 "--episode", "0", "--out", str(tmp_path / "ep.gif")]) == 0  # fmt: skip
    assert "same outcome as stored" in capsys.readouterr().out
