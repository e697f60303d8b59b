"""What the environment knows of a network before the simulation starts, read with sumolib.

For every traffic light: its stages (the green phases of its program), its incoming lanes (in the
order of its controlled links), its movements (incoming edge -> outgoing edge, with the link
indices that serve them) and its neighbours. Two traffic lights are neighbours when a road leaves
one and enters the other (thesis chapter 4: U(m) intersects Omega(n)); the graph is undirected.
Neighbours are listed clockwise from north by the bearing of their junction, so on the grid an
inner agent sees north, east, south, west.
"""

from __future__ import annotations

import math
import xml.sax
from dataclasses import dataclass, field
from pathlib import Path

from sb3_tsc.env.signals import GREEN
from sb3_tsc.errors import ScenarioError
from sb3_tsc.sumo_tools import check_sumo_xml


@dataclass
class TrafficLightSpec:
    """Static description of one traffic light (one agent)."""

    id: str
    stages: list[str]
    """Signal state string of each stage, in program order."""
    incoming_lanes: list[str]
    """Controlled incoming lanes, unique, in link order."""
    lane_lengths_m: dict[str, float]
    movements: list[tuple[str, str]]
    """Distinct (incoming edge, outgoing edge) pairs controlled by this light."""
    movement_links: dict[tuple[str, str], list[int]]
    """Link indices of each movement."""
    incoming_edges: list[str]
    outgoing_edges: list[str]
    edge_lanes: dict[str, list[str]]
    """Lanes of every incoming and outgoing edge."""
    position: tuple[float, float]
    neighbours: list[str] = field(default_factory=list)
    links: list[tuple[int, str, str]] = field(default_factory=list)
    """Every controlled connection: (link index, incoming lane, outgoing lane)."""
    program_yellow_s: float | None = None
    """Longest yellow phase of the light's program (None: the program has none)."""
    program_all_red_s: float = 0.0
    """Longest run of all-red phases after a yellow in the program."""
    program_stage_s: list[float] = field(default_factory=list)
    """Time the light's program gives each stage per cycle: its green phases and the yellow and
    all-red phases after them (their sum is the program's cycle)."""
    program_id: str | None = None
    """The network's program whose green phases are the stages."""
    lane_speeds_mps: dict[str, float] = field(default_factory=dict)
    """Speed limit of every lane of ``edge_lanes``."""
    upstream: dict[str, list[tuple[str, float]]] = field(default_factory=dict)
    """Incoming lane -> lanes upstream of it that its detection zone reaches into, across
    unsignalised junctions, with the position from which they count (m from the lane's start)."""

    @property
    def n_stages(self) -> int:
        return len(self.stages)

    def stage_movements(self, stage: int) -> list[tuple[str, str]]:
        """Movements with at least one green link in ``stage``."""
        state = self.stages[stage]
        return [m for m in self.movements if any(state[k] in GREEN for k in self.movement_links[m])]


def read_traffic_lights(net_file: str | Path, program_id: str | None = None, detection_range_m: float = 0.0) -> dict[str, TrafficLightSpec]:
    """Read every traffic light of a SUMO network.

    Parameters
    ----------
    net_file:
        A ``.net.xml`` file.
    program_id:
        Program whose green phases become the stages; default: the first program of each light.
    detection_range_m:
        Where an incoming lane is shorter than this, its zone continues upstream across
        unsignalised junctions (into every lane feeding it) until this distance from the stop
        line; a signalised junction or the network's edge ends it.
    """
    import sumolib  # imported here so that importing sb3_tsc stays cheap

    net_file = Path(net_file)
    check_sumo_xml(net_file, ("net",), "network file")
    try:
        net = sumolib.net.readNet(str(net_file), withPrograms=True)
    except xml.sax.SAXParseException as exc:
        raise ScenarioError(
            f"network file '{net_file}' is not well-formed XML ({exc.getMessage()} at line {exc.getLineNumber()}); "
            "rebuild it or give a file written by SUMO's tools"
        ) from None
    lights = net.getTrafficLights()
    if not lights:
        raise ScenarioError(f"network '{net_file}' has no traffic lights; give a network with at least one signalised junction")

    specs = {tls.getID(): _light_spec(tls, program_id) for tls in sorted(lights, key=lambda t: t.getID())}
    _link_neighbours(specs)
    if detection_range_m > 0:
        for spec in specs.values():
            spec.upstream = {lane: segs for lane in spec.incoming_lanes if (segs := _upstream_segments(net.getLane(lane), detection_range_m))}
    return specs


SIGNALISED = ("traffic_light", "traffic_light_unregulated", "traffic_light_right_on_red")


def _upstream_segments(lane, range_m: float) -> list[tuple[str, float]]:
    """Lanes upstream of ``lane`` within ``range_m`` of its end, across unsignalised junctions:
    (lane id, position from which vehicles on it are inside the zone)."""
    segments: list[tuple[str, float]] = []
    seen = {lane.getID()}
    frontier = [(lane, range_m - lane.getLength())]
    while frontier:
        current, remaining = frontier.pop()
        if remaining <= 0 or current.getEdge().getFromNode().getType() in SIGNALISED:
            continue
        for feeder in current.getIncoming():
            if feeder.getID() in seen or feeder.getEdge().getFunction() == "internal":
                continue
            seen.add(feeder.getID())
            length = feeder.getLength()
            segments.append((feeder.getID(), max(0.0, length - remaining)))
            frontier.append((feeder, remaining - length))
    return segments


def _program(tls, program_id: str | None):
    programs = tls.getPrograms()
    if program_id is not None and program_id not in programs:
        raise ScenarioError(f"traffic light '{tls.getID()}' has no program '{program_id}'; choose one of {sorted(programs)}")
    return programs[program_id] if program_id is not None else next(iter(programs.values()))


def _clearance(tls, program_id: str | None) -> tuple[float | None, float]:
    """The program's longest yellow phase and longest all-red run after a yellow (seconds)."""
    phases = _program(tls, program_id).getPhases()
    yellow: float | None = None
    all_red = 0.0
    for k, phase in enumerate(phases):
        if any(ch in "yY" for ch in phase.state):
            yellow = max(yellow or 0.0, float(phase.duration))
            run, j = 0.0, (k + 1) % len(phases)
            while j != k and set(phases[j].state) <= set("rs"):
                run += float(phases[j].duration)
                j = (j + 1) % len(phases)
            all_red = max(all_red, run)
    return yellow, all_red


def _stages(tls, program_id: str | None) -> list[str]:
    """The distinct green phases of the light's program, in program order."""
    program = _program(tls, program_id)
    stages: list[str] = []
    for phase in program.getPhases():
        state = phase.state
        if any(ch in GREEN for ch in state) and not any(ch in "yY" for ch in state) and state not in stages:
            stages.append(state)
    if not stages:
        raise ScenarioError(f"traffic light '{tls.getID()}' has no green phase; its program cannot be controlled")
    return stages


def _stage_times(tls, program_id: str | None, stages: list[str]) -> list[float]:
    """Seconds per cycle the program spends in each stage, counting the clearance after a
    green phase to the stage it ends (clearance before the first green wraps to the last)."""
    times = [0.0] * len(stages)
    current: int | None = None
    leading = 0.0
    for phase in _program(tls, program_id).getPhases():
        if phase.state in stages:
            current = stages.index(phase.state)
        if current is None:
            leading += float(phase.duration)
        else:
            times[current] += float(phase.duration)
    if current is not None:
        times[current] += leading
    return times


def _light_spec(tls, program_id: str | None) -> TrafficLightSpec:
    """One light's stages, lanes, movements and position (neighbours are linked afterwards)."""
    stages = _stages(tls, program_id)
    yellow_s, all_red_s = _clearance(tls, program_id)
    incoming: list[str] = []
    lengths: dict[str, float] = {}
    speeds: dict[str, float] = {}
    movement_links: dict[tuple[str, str], list[int]] = {}
    links: list[tuple[int, str, str]] = []
    edge_lanes: dict[str, list[str]] = {}
    in_edges: list[str] = []
    out_edges: list[str] = []
    junction_xy = None
    for in_lane, out_lane, link in sorted(tls.getConnections(), key=lambda c: c[2]):
        lane_id = in_lane.getID()
        if lane_id not in incoming:
            incoming.append(lane_id)
        ein, eout = in_lane.getEdge(), out_lane.getEdge()
        for edge, bucket in ((ein, in_edges), (eout, out_edges)):
            if edge.getID() not in bucket:
                bucket.append(edge.getID())
                edge_lanes[edge.getID()] = [lane.getID() for lane in edge.getLanes()]
            for lane in edge.getLanes():
                lengths.setdefault(lane.getID(), lane.getLength())
                speeds.setdefault(lane.getID(), lane.getSpeed())
        movement_links.setdefault((ein.getID(), eout.getID()), []).append(link)
        links.append((int(link), lane_id, out_lane.getID()))
        if junction_xy is None:
            junction_xy = ein.getToNode().getCoord()
    bad = [len(s) for s in stages if len(s) <= max(max(v) for v in movement_links.values())]
    if bad:
        raise ScenarioError(f"traffic light '{tls.getID()}' has a phase shorter than its link count; the network is inconsistent")
    return TrafficLightSpec(
        id=tls.getID(),
        stages=stages,
        incoming_lanes=incoming,
        lane_lengths_m=lengths,
        movements=list(movement_links),
        movement_links=movement_links,
        incoming_edges=in_edges,
        outgoing_edges=out_edges,
        edge_lanes=edge_lanes,
        position=(float(junction_xy[0]), float(junction_xy[1])) if junction_xy else (0.0, 0.0),
        links=links,
        program_yellow_s=yellow_s,
        program_all_red_s=all_red_s,
        program_stage_s=_stage_times(tls, program_id, stages),
        program_id=program_id if program_id is not None else next(iter(tls.getPrograms())),
        lane_speeds_mps=speeds,
    )


def _link_neighbours(specs: dict[str, TrafficLightSpec]) -> None:
    enters: dict[str, set[str]] = {}
    for spec in specs.values():
        for edge in spec.incoming_edges:
            enters.setdefault(edge, set()).add(spec.id)
    graph: dict[str, set[str]] = {tl: set() for tl in specs}
    for spec in specs.values():
        for edge in spec.outgoing_edges:
            for other in enters.get(edge, ()):
                if other != spec.id:
                    graph[spec.id].add(other)
                    graph[other].add(spec.id)
    for spec in specs.values():
        x0, y0 = spec.position

        def bearing(tl: str) -> float:
            x, y = specs[tl].position
            # clockwise angle from north, in [0, 360)
            return math.degrees(math.atan2(x - x0, y - y0)) % 360.0

        spec.neighbours = sorted(graph[spec.id], key=lambda tl: (bearing(tl), tl))
