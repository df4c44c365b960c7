"""What the client knows about a network: the schema lane of every SUMO lane and the road facts.

Schema lanes (see :mod:`qgdm_service.world.schema`): ``0`` is the right-most lane of the main
road / ring (SUMO's lane 0 is right-most too), ``-1`` a lane off it (on-ramp and acceleration
lane; roundabout approach and exit roads). In the merge network the acceleration lane is SUMO
lane 0 of edge ``acc``, so the main road's lanes there are SUMO 1, 2 = schema 0, 1. A junction's
internal lane takes the class of the lane it comes from (a vehicle entering the ring is still
on its approach until it is on the ring).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from qgdm_service.world.schema import Road

from .session import libsumo

MERGE_MAIN_EDGES = ("up", "acc", "down")
MERGE_OFF_MAIN = {"ramp": 0, "acc": 1}
"""merge: edge -> number of its SUMO lanes (from the right) that are off the main road."""
ACCELERATION_LANE = "acc_0"
ROUNDABOUT_RING_PREFIX = "ring_"


@dataclass
class NetworkModel:
    """Lane classes and road facts of the running network (built from libsumo after start)."""

    network: str
    schema_lane: dict[str, int]
    """SUMO lane id (normal and internal) -> schema lane."""
    lane_offset: dict[str, int]
    """Normal edge id -> SUMO index of its schema lane 0."""
    edge_lanes: dict[str, int]
    """Normal edge id -> number of SUMO lanes."""
    road: Road
    merge_end_x: float | None = None
    """merge: x of the end of the acceleration lane (the conflict point)."""
    ring_entry: dict[str, str] = field(default_factory=dict)
    """roundabout: approach edge -> the ring edge a vehicle entering there drives onto."""

    @classmethod
    def load(cls, network: str) -> NetworkModel:
        """Read the running simulation's lanes and classify them for ``network``."""
        lanes = libsumo.lane.getIDList()
        normal = [lane for lane in lanes if not lane.startswith(":")]
        schema_lane: dict[str, int] = {}
        lane_offset: dict[str, int] = {}
        ring_entry: dict[str, str] = {}
        edge_lanes: dict[str, int] = {}
        for lane in normal:
            edge = libsumo.lane.getEdgeID(lane)
            edge_lanes[edge] = libsumo.edge.getLaneNumber(edge)
            index = int(lane.rsplit("_", 1)[1])
            if network == "merge":
                off = MERGE_OFF_MAIN.get(edge, 0)
                lane_offset[edge] = off
                if edge == "ramp":
                    schema_lane[lane] = -1
                else:
                    schema_lane[lane] = index - off if index >= off else -1
            else:
                on_ring = edge.startswith(ROUNDABOUT_RING_PREFIX)
                lane_offset[edge] = 0
                schema_lane[lane] = index if on_ring else -1
        origin: dict[str, str] = {}
        for lane in lanes:
            for link in libsumo.lane.getLinks(lane):
                successor, via = link[0], link[4]
                if via:
                    origin.setdefault(via, lane)
                    origin.setdefault(successor, via)
                elif successor.startswith(":"):
                    origin.setdefault(successor, lane)
                if network != "merge" and not lane.startswith(":"):
                    edge = libsumo.lane.getEdgeID(lane)
                    target = libsumo.lane.getEdgeID(successor)
                    if edge.endswith("_in") and target.startswith(ROUNDABOUT_RING_PREFIX):
                        ring_entry[edge] = target
        for lane in lanes:
            if lane.startswith(":"):
                source = lane
                while source.startswith(":") and source in origin:
                    source = origin[source]
                schema_lane[lane] = schema_lane.get(source, -1)
        if network == "merge":
            main_lanes = libsumo.edge.getLaneNumber("down")
            road = Road(
                lane_count=main_lanes,
                lane_width=libsumo.lane.getWidth("down_0"),
                speed_limit=libsumo.lane.getMaxSpeed("down_0"),
            )
            end_x = libsumo.lane.getShape(ACCELERATION_LANE)[-1][0]
            return cls(network, schema_lane, lane_offset, edge_lanes, road, merge_end_x=end_x)
        ring = next(lane for lane in normal if lane.startswith(ROUNDABOUT_RING_PREFIX))
        approach = next(lane for lane in normal if lane.endswith("_in_0"))
        road = Road(
            lane_count=libsumo.edge.getLaneNumber(libsumo.lane.getEdgeID(ring)),
            lane_width=libsumo.lane.getWidth(ring),
            speed_limit=libsumo.lane.getMaxSpeed(approach),
        )
        return cls(network, schema_lane, lane_offset, edge_lanes, road, ring_entry=ring_entry)

    def sumo_lane_index(self, edge: str, schema_lane: int) -> int | None:
        """SUMO lane index on ``edge`` of a schema lane, None if the edge has no such lane."""
        offset = self.lane_offset.get(edge)
        if offset is None:
            return None
        index = schema_lane + offset
        return index if 0 <= index < self.edge_lanes[edge] else None
