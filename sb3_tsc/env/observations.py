"""What an agent observes, chosen by name (``EnvConfig.observation``).

Each observation is built once for an env (``make_observation(name, env)``), declares every
agent's space exactly, and turns the env's reading of the step (``env.snapshot``, the signal
timers) into every live agent's vector:

* ``thesis`` (thesis 4.1.1): per incoming lane its occupancy ratio ``min(1, 7 m * vehicles / 150 m)``,
  then per lane its queue ratio ``min(1, 7 m * halting / 150 m)``; the one-hot of the active stage;
  the stage's elapsed time over the maximum green. ``2 |lanes| + |stages| + 1`` values in [0, 1].
* ``lanes``: per incoming lane, four values in [0, 1]: approaching vehicles and queue over the
  zone's capacity (range over footprint), the accumulated waiting of its vehicles over capacity
  times the maximum green, and their mean speed over the lane's limit (0 for an empty lane); then
  the stage one-hot and elapsed time. ``4 |lanes| + |stages| + 1`` values; any number of lanes.
* ``pressure``: per movement (incoming edge -> outgoing edge), the vehicles on the incoming edge
  minus those on the outgoing one, over the incoming zone's capacity and clipped to [-1, 1]; then
  the stage one-hot and elapsed time. ``|movements| + |stages| + 1`` values.

Lanes are in the order of the light's controlled links; movements in the light's order. "The
maximum green" in these scales is capped at :data:`TIME_SCALE_CAP_S` (a protocol without a maximum
green, such as the benchmark maps', would otherwise squeeze the time features to 0).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from sb3_tsc.errors import ConfigError

TIME_SCALE_CAP_S = 120.0
"""Longest time scale of the time features (s)."""


class Observation:
    """Base of the observations: the stage one-hot and elapsed time that every one ends with.

    Parameters
    ----------
    env:
        The env (its lights, probe and configuration are read once here).
    """

    name = ""
    needs_speeds = False
    """True when it reads every vehicle's speed (the env then keeps them in its reading)."""
    low = 0.0

    def __init__(self, env: Any) -> None:
        self.index = env.probe.index
        self.lights = env.lights
        self.capacity_veh = env.config.detection_range_m / env.config.vehicle_footprint_m
        # time features run from 0 to 1 over the maximum green, or over TIME_SCALE_CAP_S when the
        # maximum green is longer (a protocol without one): a stage's age and the waiting stay legible
        self.time_scale_s = min(env.config.timing.max_green_s, TIME_SCALE_CAP_S)
        self.sizes = {a: self.size(spec) + spec.n_stages + 1 for a, spec in env.lights.items()}

    def size(self, spec: Any) -> int:
        """Values before the stage one-hot for the light ``spec``."""
        raise NotImplementedError

    def space(self, agent: str) -> gymnasium.spaces.Box:
        return gymnasium.spaces.Box(low=self.low, high=1.0, shape=(self.sizes[agent],), dtype=np.float32)

    def lane_values(self, env: Any, agent: str) -> np.ndarray:
        """The values before the stage one-hot for ``agent``, from ``env.snapshot``."""
        raise NotImplementedError

    def observe(self, env: Any) -> dict[str, np.ndarray]:
        """Every live agent's observation."""
        out = {}
        for agent in env.agents:
            timer = env.timers[agent]
            stage = np.zeros(self.lights[agent].n_stages + 1)
            stage[timer.stage] = 1.0
            stage[-1] = min(timer.elapsed_s, self.time_scale_s) / self.time_scale_s
            out[agent] = np.concatenate([self.lane_values(env, agent), stage]).astype(np.float32)
        return out


class ThesisObservation(Observation):
    """Occupancy and queue ratio per lane, stage one-hot, elapsed time (thesis 4.1.1)."""

    name = "thesis"

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        # every agent's observation is a slice of one vector: [occupancy, queue, stage one-hot, elapsed]
        bounds, occupancy_at, lane_of = [], [], []
        offset = 0
        for agent, spec in env.lights.items():
            lanes = np.array([self.index[lane] for lane in spec.incoming_lanes])
            occupancy_at.append(np.arange(offset, offset + len(lanes)))
            lane_of.append(lanes)
            bounds.append((offset, offset + self.sizes[agent], len(lanes)))
            offset += self.sizes[agent]
        self.bounds = dict(zip(env.lights, bounds))
        self.total = offset
        self.occupancy_at = np.concatenate(occupancy_at)
        self.queue_at = np.concatenate([o + n for o, (_s, _e, n) in zip(occupancy_at, bounds)])
        self.lanes = np.concatenate(lane_of)

    def size(self, spec: Any) -> int:
        return 2 * len(spec.incoming_lanes)

    def observe(self, env: Any) -> dict[str, np.ndarray]:
        # one vector for all agents (this is every control step's hottest code)
        snap = env.snapshot
        scale = 1.0 / self.capacity_veh
        flat = np.zeros(self.total)
        flat[self.occupancy_at] = np.minimum(1.0, snap.lane_count[self.lanes] * scale)
        flat[self.queue_at] = np.minimum(1.0, snap.lane_halting[self.lanes] * scale)
        for agent, timer in env.timers.items():
            start, end, n_lanes = self.bounds[agent]
            flat[start + 2 * n_lanes + timer.stage] = 1.0
            flat[end - 1] = min(timer.elapsed_s, self.time_scale_s) / self.time_scale_s
        flat32 = flat.astype(np.float32)
        return {a: flat32[self.bounds[a][0] : self.bounds[a][1]].copy() for a in env.agents}


class LaneObservation(Observation):
    """Approaching vehicles, queue, accumulated waiting and mean speed per lane, stage, elapsed time."""

    name = "lanes"
    needs_speeds = True

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.lanes = {a: [self.index[lane] for lane in s.incoming_lanes] for a, s in env.lights.items()}
        self.limits = {a: np.array([s.lane_speeds_mps.get(lane, 0.0) or 1.0 for lane in s.incoming_lanes]) for a, s in env.lights.items()}

    def size(self, spec: Any) -> int:
        return 4 * len(spec.incoming_lanes)

    def lane_values(self, env: Any, agent: str) -> np.ndarray:
        snap = env.snapshot
        lanes = self.lanes[agent]
        wait, speed = snap.accumulated_wait_s, snap.speed_mps
        waits = np.array([sum(wait.get(v, 0.0) for v in snap.lane_ids[k]) for k in lanes])
        mean_speed = np.array([sum(speed.get(v, 0.0) for v in snap.lane_ids[k]) / len(snap.lane_ids[k]) if snap.lane_ids[k] else 0.0 for k in lanes])
        values = np.stack(
            [
                snap.lane_count[lanes] / self.capacity_veh,
                snap.lane_halting[lanes] / self.capacity_veh,
                waits / (self.capacity_veh * self.time_scale_s),
                mean_speed / self.limits[agent],
            ],
            axis=1,
        )
        return np.clip(values, 0.0, 1.0).ravel()


class PressureObservation(Observation):
    """Per movement: vehicles in minus vehicles out over capacity, in [-1, 1]; stage, elapsed time."""

    name = "pressure"
    low = -1.0

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.edges = {a: [([self.index[ln] for ln in s.edge_lanes[i]], [self.index[ln] for ln in s.edge_lanes[o]]) for i, o in s.movements] for a, s in env.lights.items()}

    def size(self, spec: Any) -> int:
        return len(spec.movements)

    def lane_values(self, env: Any, agent: str) -> np.ndarray:
        count = env.snapshot.lane_count
        pressure = np.array([count[ins].sum() - count[outs].sum() for ins, outs in self.edges[agent]])
        return np.clip(pressure / self.capacity_veh, -1.0, 1.0)


OBSERVATIONS: dict[str, type[Observation]] = {cls.name: cls for cls in (ThesisObservation, LaneObservation, PressureObservation)}
"""The observations by name."""


def check_observation(name: str) -> None:
    """One-line error for an unknown observation name."""
    if name not in OBSERVATIONS:
        raise ConfigError(f"unknown observation '{name}'; choose one of {', '.join(OBSERVATIONS)}")


def make_observation(name: str, env: Any) -> Observation:
    """The observation ``name`` built for ``env``."""
    check_observation(name)
    return OBSERVATIONS[name](env)
