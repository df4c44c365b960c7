"""The common frame of a game: the vehicles that matter, players first, with named columns.

Vehicles are mapped to one frame: ``x`` (m, centre, along the road) and ``y`` (m, lateral,
``lane * lane_width + d``). In a roundabout ``x = -(conflict_distance + length / 2)``, so the
ego's entry point is ``x = 0``; an approach-road vehicle (lane -1) is on the ring once its
front passes ``x = 0``. Columns are Python lists for scalar look-ups (a dozen vehicles cost
less in plain loops than in numpy calls) and one numpy array for the payoffs' vector maths.
"""

from __future__ import annotations

import math

import msgspec
import numpy as np


class Frame(msgspec.Struct, frozen=True, eq=False):
    """The vehicles that matter, players first (frame index 0 is the ego)."""

    ids: tuple[str, ...]
    lane_width: float
    columns: np.ndarray
    """``x, y, speed, length, width, lane`` stacked, shape ``(6, N)``."""
    x: list[float]
    """Centre along the road, m."""
    y: list[float]
    """Lateral position, m."""
    speed: list[float]
    length: list[float]
    width: list[float]
    lane: list[float]
    """Lane index per vehicle (as floats)."""

    @classmethod
    def of(cls, ids: tuple[str, ...], rows: list[tuple[float, ...]], lane_width: float) -> Frame:
        """The frame of ``rows``: one ``x, y, speed, length, width, lane`` per vehicle of ``ids``
        (one comprehension over the vehicles costs less than six over the columns)."""
        columns = np.array(rows).T.copy()
        return cls(ids, lane_width, columns, *columns.tolist())

    def gap(self, behind: int, ahead: int) -> float:
        """Bumper-to-bumper gap from vehicle ``behind`` to vehicle ``ahead``, m."""
        length = self.length
        return self.x[ahead] - self.x[behind] - 0.5 * (length[ahead] + length[behind])

    def neighbour(
        self, index: int, lane: int, *, ahead: bool = True, joins_ring: bool = False
    ) -> int | None:
        """The nearest vehicle ahead of (``ahead=False``: behind) vehicle ``index`` on ``lane``.

        ``joins_ring``: the path goes on to ring lane 0 at ``x = 0`` (a roundabout approach),
        so ring vehicles whose rear has passed that point are on it too. Ties: the first in
        frame order.
        """
        x, lanes, length = self.x, self.lane, self.length
        here, nearest = x[index], None
        # One loop per direction, nearer than the best so far tested first: most vehicles fail
        # that test (half the time of one loop choosing the test per vehicle).
        if ahead:
            best = math.inf
            for j, xj in enumerate(x):
                if (
                    here < xj < best
                    and j != index
                    and (
                        lanes[j] == lane
                        or (joins_ring and lanes[j] == 0 and xj - 0.5 * length[j] >= 0.0)
                    )
                ):
                    best, nearest = xj, j
        else:
            best = -math.inf
            for j, xj in enumerate(x):
                if (
                    best < xj <= here
                    and j != index
                    and (
                        lanes[j] == lane
                        or (joins_ring and lanes[j] == 0 and xj - 0.5 * length[j] >= 0.0)
                    )
                ):
                    best, nearest = xj, j
        return nearest


def path_leader(frame: Frame, scenario: str) -> int | None:
    """The ego's leader on its own path (a roundabout ego joins ring lane 0 at ``x = 0``)."""
    ego_lane = int(frame.lane[0])
    return frame.neighbour(0, ego_lane, joins_ring=scenario == "roundabout" and ego_lane < 0)
