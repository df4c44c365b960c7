"""``make demo``: the most complete path that works today, end to end, with a results table."""

from __future__ import annotations

import time

from .engine import GAME_METHODS, Game, solve

# A 2-player merge dilemma (two pure NE) and a 3-player one, payoffs in [0, 1].
GAMES = {
    "merge-2p": Game.create(
        [[[0.20, 0.90], [0.60, 0.50]], [[0.20, 0.70], [0.90, 0.50]]],
        [["merge", "decelerate"], ["accelerate", "decelerate"]],
    ),
    "merge-3p": Game.create(
        [
            [[[0.40, 0.75], [0.70, 0.90]], [[0.55, 0.57], [0.58, 0.60]]],
            [[[0.30, 0.65], [0.35, 0.60]], [[0.80, 0.50], [0.82, 0.55]]],
            [[[0.35, 0.30], [0.66, 0.62]], [[0.81, 0.79], [0.52, 0.50]]],
        ],
        [["merge", "decelerate"], ["accelerate", "decelerate"], ["accelerate", "decelerate"]],
    ),
}


def main() -> None:
    print(f"{'game':<10} {'method':<8} {'decision':<11} {'step':<17} {'EU':<22} {'µs':>7}")
    for name, game in GAMES.items():
        for method in GAME_METHODS:
            start = time.perf_counter()
            d = solve(game, method)
            us = (time.perf_counter() - start) * 1e6
            eu = (
                "-"
                if d.expected_utility is None
                else " ".join(f"{x:.3f}" for x in d.expected_utility)
            )
            print(f"{name:<10} {method:<8} {d.action_label:<11} {d.step:<17} {eu:<22} {us:7.1f}")


if __name__ == "__main__":
    main()
