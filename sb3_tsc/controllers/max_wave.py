"""Greedy control by the largest wave (RESCO's "Greedy", MAXWAVE): every light requests the stage
whose green lanes hold the most vehicles.

A lane's wave is the number of vehicles on it within the detection range, queued or approaching;
a stage's wave is the sum over the distinct incoming lanes that have green (protected or
permissive) in it. Unlike Max Pressure it ignores what lies downstream. Ties keep the current
stage; a stage that must end (maximum green) is excluded.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_tsc.controllers.max_pressure import choose_stage


class MaxWave:
    """The greedy controller of the field's benchmark: the stage of the largest wave."""

    def __init__(self) -> None:
        self._stage_lanes: dict[str, list[np.ndarray]] = {}

    def reset(self, env: Any) -> None:
        index = env.probe.index
        self._stage_lanes = {
            agent: [np.array(sorted({index[i] for k, i, _o in spec.links if state[k] in "Gg"}), dtype=np.intp) for state in spec.stages]
            for agent, spec in env.lights.items()
        }

    def stage_waves(self, env: Any, agent: str) -> list[float]:
        """Wave of each stage of ``agent``: vehicles on its green incoming lanes."""
        count = env.snapshot.lane_count
        return [float(count[lanes].sum()) for lanes in self._stage_lanes[agent]]

    def act(self, env: Any) -> dict[str, int]:
        return {agent: choose_stage(self.stage_waves(env, agent), timer.stage, timer.must_switch) for agent, timer in env.timers.items()}
