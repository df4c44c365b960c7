"""Benchmark of one engine decision: ``solve(game, method)`` on an already-built ``Game``.

Payoff construction and validation are excluded. For each shape (2x2, 2x2x2, 3x3) and method,
two pools of seeded random games with payoffs in [0, 1]: "step 3" games (no dominant EV action
and zero or several pure NE, so the probability source and EU actually run) and the "mix" as
drawn. The target applies to the step-3 median; ``--check`` exits 1 if any row misses.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time

import numpy as np

from qgdm_service.engine import GAME_METHODS, Game, solve

SHAPES = ((2, 2), (2, 2, 2), (3, 3))
TARGETS_US: dict[tuple[str, tuple[int, ...]], float] = {
    **{(m, (2, 2)): 30.0 for m in ("qgdm-u", "qgdm-g", "cg-epd", "cg-ne")},
    **{(m, s): 60.0 for m in ("qgdm-u", "qgdm-g", "cg-epd", "cg-ne") for s in SHAPES[1:]},
    **{("cg-ms", s): 250.0 for s in SHAPES[1:]},
}
"""Median µs per decision on step-3 games; cg-ms on 2x2 has no target."""


def reaches_step3(game: Game) -> bool:
    """No dominant EV action and not exactly one pure NE: the probability source runs."""
    return solve(game, "cg-epd").step == "expected_utility"


def game_pools(
    shape: tuple[int, ...], size: int, seed: int
) -> tuple[list[Game], list[Game], float]:
    """``size`` games as drawn, ``size`` step-3 games, and the step-3 share of the drawn ones."""
    rng = np.random.default_rng(seed)

    def draw() -> Game:
        return Game.create(rng.random((len(shape), *shape)))

    mix = [draw() for _ in range(size)]
    step3 = [g for g in mix if reaches_step3(g)]
    share = len(step3) / size
    while len(step3) < size:
        game = draw()
        if reaches_step3(game):
            step3.append(game)
    return mix, step3[:size], share


def time_solve(games: list[Game], method: str, repeat: int, warmup: int) -> np.ndarray:
    """Wall time per ``solve`` call in µs, cycling through ``games``."""
    for i in range(warmup):
        solve(games[i % len(games)], method)
    samples = np.empty(repeat)
    clock = time.perf_counter_ns
    for i in range(repeat):
        game = games[i % len(games)]
        start = clock()
        solve(game, method)
        samples[i] = clock() - start
    return samples / 1e3


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.engine", description=__doc__)
    parser.add_argument("--repeat", type=int, default=4000, help="timed calls per row and pool")
    parser.add_argument("--warmup", type=int, default=200, help="untimed calls per row first")
    parser.add_argument("--games", type=int, default=64, help="games per pool")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random games")
    parser.add_argument("--method", action="append", choices=GAME_METHODS, help="default: all")
    parser.add_argument("--check", action="store_true", help="exit 1 if any row misses")
    args = parser.parse_args(argv)
    print(f"engine: solve(game, method) on a built Game, {args.repeat} calls per row and pool "
          f"after {args.warmup} warm-up, {args.games} games per pool (seed {args.seed}); "
          f"{platform.python_implementation()} {platform.python_version()}, "
          f"numpy {np.__version__}, {platform.machine()}")  # fmt: skip
    print("target: the step-3 median must not exceed the target column (µs)")
    header = (f"{'shape':<6} {'method':<7} {'step3 med':>9} {'step3 p99':>9} {'mix med':>8} "
              f"{'mix p99':>8} {'target':>7}  result")  # fmt: skip
    print(header + "   (µs)")
    missed = 0
    shares = []
    for shape in SHAPES:
        mix, step3, share = game_pools(shape, args.games, args.seed)
        shares.append(f"{'x'.join(map(str, shape))} {share:.0%}")
        for method in args.method or GAME_METHODS:
            hard = np.percentile(time_solve(step3, method, args.repeat, args.warmup), [50, 99])
            drawn = np.percentile(time_solve(mix, method, args.repeat, args.warmup), [50, 99])
            target = TARGETS_US.get((method, shape))
            if target is None:
                verdict, target_text = "-", "-"
            else:
                ok = hard[0] <= target
                missed += not ok
                verdict, target_text = ("PASS" if ok else "MISS"), f"{target:g}"
            print(f"{'x'.join(map(str, shape)):<6} {method:<7} {hard[0]:>9.1f} {hard[1]:>9.1f} "
                  f"{drawn[0]:>8.1f} {drawn[1]:>8.1f} {target_text:>7}  {verdict}")  # fmt: skip
    print(f"share of step-3 games in the mix: {', '.join(shares)}")
    print(f"{missed} row(s) missed the target" if missed else "all rows met the target")
    return 1 if args.check and missed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
