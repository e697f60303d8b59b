"""Max Pressure control (Varaiya 2013): on edges, in the notation of thesis equations 5.1 to 5.3
(``MaxPressure``, the thesis grid's benchmark), and on lanes (``LaneMaxPressure``, for networks
with turn lanes).

For a movement from incoming edge l to outgoing edge m,

    w(l, m) = q(l, m) - sum_{n in O_m} p(m, n) q(m, n)                         (5.1)

with movement queues q(l, m) = q_l p(l, m): the halting vehicles of edge l within the detection
range, split by the measured turning proportion p(l, m). When m does not enter another
controlled light its movements are unknown and the downstream term is m's own queue. A stage's
pressure is

    gamma(sigma) = sum_{(l, m) in sigma} w(l, m) s(l, m)                       (5.2)

and every light requests the stage of highest pressure (5.3); ties keep the current stage.

Where every lane of an incoming edge serves one outgoing edge only (dedicated turn lanes, as on
networks with left-turn bays), the movement queue needs no estimate: q(l, m) is the halting
vehicles of the lanes of l that lead to m. Splitting such an edge's queue by its turning
proportions instead would starve a full left lane whose movement carries a small share of the
edge's traffic. Edges whose lanes serve several movements (the thesis grid's) keep the estimate.
Saturation flows are ``saturation_flow_veh_h_per_lane`` times the lanes of the incoming edge,
the same for every movement of an approach: the thesis's assumption that shared straight/turn
lanes have about the same saturation flow. On the grid, where both approaches have two lanes
and the downstream terms of the two stages are the same, this reduces to longest queue first.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_tsc.errors import ConfigError


class _Layout:
    """Every light's movements in one array, and each stage as a row of movement counts, so
    that one control step's pressures are a handful of array operations."""

    def __init__(self, lights: dict[str, Any], saturation_flow_veh_h_per_lane: float) -> None:
        self.lights = lights
        self.movements = [mv for spec in lights.values() for mv in spec.movements]
        index = {mv: k for k, mv in enumerate(self.movements)}
        self.from_edges = sorted({l for l, _m in self.movements})
        self.to_edges = sorted({m for _l, m in self.movements})
        from_at = {e: k for k, e in enumerate(self.from_edges)}
        to_at = {e: k for k, e in enumerate(self.to_edges)}
        self.from_idx = np.array([from_at[l] for l, _m in self.movements], dtype=np.intp)
        self.to_idx = np.array([to_at[m] for _l, m in self.movements], dtype=np.intp)
        self.share_keys = [(from_at[l], m) for l, m in self.movements]
        self.saturation = np.array(
            [saturation_flow_veh_h_per_lane * len(spec.edge_lanes[l]) for spec in lights.values() for l, _m in spec.movements]
        )
        rows, self.stage_slices = [], {}
        for agent, spec in lights.items():
            first = len(rows)
            for k in range(spec.n_stages):
                row = np.zeros(len(self.movements))
                for mv in spec.stage_movements(k):
                    row[index[mv]] += 1.0
                rows.append(row)
            self.stage_slices[agent] = slice(first, len(rows))
        self.stages = np.array(rows).reshape(len(rows), len(self.movements))
        self.dedicated = dedicated_lanes(lights)


def dedicated_lanes(lights: dict[str, Any]) -> dict[str, dict[str, list[str]]]:
    """Incoming edge -> outgoing edge -> its lanes, for every edge whose controlled lanes each lead
    to one outgoing edge only (other edges are left out)."""
    lane_edge = {lane: edge for spec in lights.values() for edge, lanes in spec.edge_lanes.items() for lane in lanes}
    leads: dict[str, dict[str, set[str]]] = {}
    for spec in lights.values():
        for _k, in_lane, out_lane in spec.links:
            leads.setdefault(lane_edge[in_lane], {}).setdefault(in_lane, set()).add(lane_edge[out_lane])
    out: dict[str, dict[str, list[str]]] = {}
    for edge, per_lane in leads.items():
        if all(len(targets) == 1 for targets in per_lane.values()):
            by_target: dict[str, list[str]] = {}
            for lane, targets in sorted(per_lane.items()):
                by_target.setdefault(next(iter(targets)), []).append(lane)
            out[edge] = by_target
    return out


class MaxPressure:
    """Max Pressure controller.

    Parameters
    ----------
    saturation_flow_veh_h_per_lane:
        Saturation flow of one lane.
    """

    def __init__(self, saturation_flow_veh_h_per_lane: float = 1800.0) -> None:
        self.saturation_flow_veh_h_per_lane = saturation_flow_veh_h_per_lane
        self._layout: _Layout | None = None

    def reset(self, env: Any) -> None:
        env.count_turns()  # the turning proportions of equation 5.1
        self._layout = _Layout(env.lights, self.saturation_flow_veh_h_per_lane)

    def _pressures(self, env: Any) -> tuple[_Layout, np.ndarray]:
        """Every stage's pressure (equation 5.2), the stages of each light in a row."""
        layout = self._layout
        if layout is None or layout.lights is not env.lights:
            layout = self._layout = _Layout(env.lights, self.saturation_flow_veh_h_per_lane)
        queues = env.edge_queues.get
        shares = env.turn_proportions
        controlled_entries = env.controlled_edges
        dedicated = layout.dedicated
        if dedicated:
            halting, index = env.snapshot.lane_halting, env.probe.index

        def movement_queue(l: str, m: str, q_l: float, p_lm: float) -> float:
            if l in dedicated:  # measured on the lanes that lead to m
                return float(sum(halting[index[lane]] for lane in dedicated[l].get(m, ())))
            return q_l * p_lm  # estimated by the turning proportion (equation 5.1)

        def downstream(m: str) -> float:
            q_m = queues(m, 0.0)
            if m not in controlled_entries:
                return q_m
            return sum(p * movement_queue(m, n, q_m, p) for n, p in shares(m).items())

        from_shares = [shares(l) for l in layout.from_edges]
        q_from = np.array([queues(l, 0.0) for l in layout.from_edges])
        upstream = np.array([movement_queue(l, m, q_from[k], from_shares[k].get(m, 0.0)) for (k, m), (l, _m) in zip(layout.share_keys, layout.movements)])
        down = np.array([downstream(m) for m in layout.to_edges])
        weights = layout.saturation * (upstream - down[layout.to_idx])
        return layout, layout.stages @ weights

    def stage_pressures(self, env: Any, agent: str) -> list[float]:
        """Pressure of each stage of ``agent`` (equation 5.2)."""
        layout, pressures = self._pressures(env)
        return pressures[layout.stage_slices[agent]].tolist()

    def choose(self, pressures: list[float], current: int, must_switch: bool) -> int:
        """See :func:`choose_stage`."""
        return choose_stage(pressures, current, must_switch)

    def act(self, env: Any) -> dict[str, int]:
        env.count_turns()  # idempotent; keeps the count going when reset was skipped
        layout, pressures = self._pressures(env)
        slices = layout.stage_slices
        return {agent: choose_stage(pressures[slices[agent]].tolist(), timer.stage, timer.must_switch) for agent, timer in env.timers.items()}


def choose_stage(pressures: list[float], current: int, must_switch: bool) -> int:
    """Stage of highest pressure; the current one wins ties; excluded when it must end.

    Pressures within a relative 1e-9 of the best count as tied, so that sums of the same
    terms in another order do not decide a switch.
    """
    candidates = [k for k in range(len(pressures)) if not (must_switch and k == current)] or [current]
    best = max(pressures[k] for k in candidates)
    tol = 1e-9 * max(1.0, abs(best))
    tied = [k for k in candidates if pressures[k] >= best - tol]
    return current if current in tied else tied[0]


class LaneMaxPressure:
    """Max Pressure on lanes (Varaiya 2013, with lane queues as in MPLight / PressLight).

    The pressure of a controlled link from in-lane i to out-lane j is ``q_i - q_j``: the halting
    vehicles of i within the detection range minus those of j within the detection range of j's
    end. Where j enters another light, each of j's links carries j's whole queue, so their mean
    is ``q_j``; where j leaves the network, ``q_j`` is what spills back from its exit. A stage's
    pressure is the sum over its green links, a permissive link (``g``: yields to opposing
    traffic) weighted by ``permissive_weight``, so a protected-left stage can win over the
    through stage that lets the same lefts go only when there is a gap. Ties keep the current
    stage; a stage that must end is excluded.

    Parameters
    ----------
    permissive_weight:
        Weight of a permissive (``g``) link's pressure, in [0, 1]; protected (``G``) links weigh 1.
    """

    def __init__(self, permissive_weight: float = 0.5) -> None:
        if not 0.0 <= float(permissive_weight) <= 1.0:
            raise ConfigError(f"permissive_weight {permissive_weight} is outside [0, 1]; give a weight between 0 and 1")
        self.permissive_weight = float(permissive_weight)
        self._stages: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}

    def reset(self, env: Any) -> None:
        index = env.probe.index
        self._stages = {}
        for agent, spec in env.lights.items():
            per_stage = []
            for state in spec.stages:
                green = [(i, o, 1.0 if state[k] == "G" else self.permissive_weight) for k, i, o in spec.links if state[k] in "Gg"]
                per_stage.append(
                    (
                        np.array([index[i] for i, _o, _w in green], dtype=np.intp),
                        np.array([index[o] for _i, o, _w in green], dtype=np.intp),
                        np.array([w for _i, _o, w in green], dtype=np.float64),
                    )
                )
            self._stages[agent] = per_stage

    def stage_pressures(self, env: Any, agent: str) -> list[float]:
        """Pressure of each stage of ``agent``."""
        halting = env.snapshot.lane_halting
        return [float(np.dot(w, halting[i] - halting[o])) for i, o, w in self._stages[agent]]

    def act(self, env: Any) -> dict[str, int]:
        return {agent: choose_stage(self.stage_pressures(env, agent), timer.stage, timer.must_switch) for agent, timer in env.timers.items()}
