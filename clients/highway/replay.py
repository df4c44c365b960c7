"""Re-play one stored episode of a run, check it comes out as stored, and film it.

The episode is played again from its seed with the run's frequencies (run.json) and in-process
decisions of today's code, rendered offscreen by highway-env once per decision step, and its
row is compared with the stored one (every column but the wall-clock ones). A row with
fallback decisions cannot be replayed exactly: those came from the client's deadline.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qgdm_bench.highway.episode import RunSettings, run_episode
from qgdm_bench.highway.scenarios import POLICY_FREQUENCY, make_scenario
from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.evaluation.rows import NOT_REPLAYED, to_row
from qgdm_service.evaluation.store import ResultsStore
from qgdm_service.world.decide import decide

VIDEO_SUFFIXES = (".gif", ".mp4")
MP4_HINT = "pip install 'imageio[ffmpeg]'"


class ReplayError(RuntimeError):
    """The episode cannot be replayed or filmed as asked (the text says why)."""


@dataclass(frozen=True)
class Replayed:
    """A replayed episode: its row, the stored one, the columns that differ, the frames."""

    record: EpisodeRecord
    stored: EpisodeRecord
    differences: dict[str, tuple[str, str]]
    frames: list[np.ndarray]
    fps: float
    """Frames per second of real time: the decision rate."""


def stored_episode(run: Path, scenario: str, method: str, episode: int) -> EpisodeRecord:
    """The stored row of (scenario, method, episode) in run directory ``run``."""
    store = ResultsStore(run)
    if not store.path.is_file():
        raise ReplayError(f"{store.path} does not exist: not a qgdm-bench run directory")
    for record in reversed(store.records()):
        if (record.scenario, record.method, record.episode) == (scenario, method, episode):
            return record
    raise ReplayError(f"{run} holds no row of {scenario} / {method} / episode {episode}")


def run_settings(run: Path, record: EpisodeRecord) -> RunSettings:
    """The settings ``record`` was played with: its seed, the run's frequencies."""
    stored = ResultsStore(run).read_run()
    identity = stored.get("identity") or stored  # runs before identities: at top level
    return RunSettings(
        scenarios=(record.scenario,),
        methods=(record.method,),
        episodes=record.episode + 1,
        seed=record.seed - record.episode,
        simulation_frequency=identity.get("simulation_frequency"),
        policy_frequency=identity.get("policy_frequency"),
        time_limit=identity.get("time_limit"),
    )


def replay(run: Path, scenario: str, method: str, episode: int) -> Replayed:
    """Play the stored episode again, rendering one frame per decision step."""
    stored = stored_episode(run, scenario, method, episode)
    settings = run_settings(run, stored)
    config = {**settings.env_config(), "offscreen_rendering": True}
    env = make_scenario(scenario, config, render_mode="rgb_array")
    frames: list[np.ndarray] = []
    try:
        record = run_episode(
            env, decide, scenario, method, episode, stored.seed, lambda: frames.append(env.render())
        )
    finally:
        env.close()
    new, old = to_row(record), to_row(stored)
    differences = {
        name: (old.get(name, ""), cell)
        for name, cell in new.items()
        if name not in NOT_REPLAYED and old.get(name, "") != cell
    }
    fps = settings.policy_frequency or POLICY_FREQUENCY
    return Replayed(record, stored, differences, frames, fps)


def video_writer(path: Path) -> Callable[[list[np.ndarray], float], None]:
    """The writer of ``path`` (``writer(frames, fps)``): a GIF with Pillow, or for a .mp4 name
    an MP4 with imageio and ffmpeg; ReplayError, before any work, if it cannot be written."""
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ReplayError(f"--out must end in {' or '.join(VIDEO_SUFFIXES)}, got {path.name}")
    if suffix == ".gif":
        return lambda frames, fps: _write_gif(frames, path, fps)
    try:
        import imageio.v2 as imageio
    except ModuleNotFoundError:
        raise ReplayError(f"writing MP4 needs imageio and ffmpeg: {MP4_HINT}") from None

    def write_mp4(frames: list[np.ndarray], fps: float) -> None:
        try:
            imageio.mimwrite(path, frames, fps=fps, macro_block_size=1)
        except (ValueError, RuntimeError, OSError) as exc:
            raise ReplayError(f"cannot write {path} ({exc}); MP4 needs {MP4_HINT}") from None

    return write_mp4


def _write_gif(frames: list[np.ndarray], path: Path, fps: float) -> None:
    """An animated GIF that loops, one frame every 1 / fps s."""
    from PIL import Image

    images = [Image.fromarray(frame) for frame in frames]
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0
    )
