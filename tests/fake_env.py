"""A traffic-signal env without SUMO, for runner tests: the attributes the runner reads, no more.

Three agents in a row (``a - b - c``), 3 observation values, 2 stages. Every control step takes
5 simulated s. Agent k earns 1 when its action equals ``(step + k) % 2`` and 0 otherwise; its
observation is ``[step parity, k / 2, its last reward]``. Everything is deterministic given
the actions. With ``tripinfo``, closing the env writes one arrived trip per control step whose
time loss is the number of agents that missed their target.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

AGENTS = ["a", "b", "c"]
CONTROL_STEP_S = 5.0


def target_action(step: int, index: int) -> int:
    return (step + index) % 2


class FakeSignalEnv(ParallelEnv):
    """Built by ``EnvFactory(env_class=FakeSignalEnv)`` like the real env."""

    metadata = {"name": "fake_signals_v0", "render_modes": [], "is_parallelizable": True}
    render_mode = None
    decision_every = 0  # > 0: agents have a choice only every this many steps (infos say so)

    def __init__(self, scenario: Any, config: Any, work_dir: Any = None, warmup_controller: Any = None, tripinfo: bool = True) -> None:
        self.scenario = scenario
        self.config = config
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.neighbours = {"a": ["b"], "b": ["a", "c"], "c": ["b"]}
        self.tripinfo_file = Path(work_dir or ".") / "tripinfo.xml" if tripinfo else None
        self.time_losses: list[float] = []
        self.episode_seed: int | None = None
        self.time_s = 0.0
        self.begin_s = 0.0
        self.sumo_summary_file = None
        self.step_metrics: dict[str, float] = {}
        self.steps = 0
        self.last_rewards = {a: 0.0 for a in AGENTS}
        self.obs_spaces = {a: gymnasium.spaces.Box(0.0, 1.0, (3,), np.float32) for a in AGENTS}
        self.act_spaces = {a: gymnasium.spaces.Discrete(2) for a in AGENTS}

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.obs_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return self.act_spaces[agent]

    def _obs(self) -> dict[str, np.ndarray]:
        return {a: np.array([self.steps % 2, k / 2, self.last_rewards[a]], dtype=np.float32) for k, a in enumerate(AGENTS)}

    @property
    def elapsed_s(self) -> float:
        return self.time_s - self.begin_s

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.episode_seed = int(np.random.default_rng(seed).integers(0, 2**31 - 1))
        self.time_s = float(self.config.warmup_s)
        self.steps = 0
        self.last_rewards = {a: 0.0 for a in AGENTS}
        self.agents = list(AGENTS)
        self.time_losses = []
        return self._obs(), {a: {} for a in AGENTS}

    def step(self, actions: dict[str, int]):
        rewards = {a: float(int(actions[a]) == target_action(self.steps, k)) for k, a in enumerate(AGENTS)}
        self.steps += 1
        self.time_s += CONTROL_STEP_S
        self.last_rewards = rewards
        self.time_losses.append(len(AGENTS) - sum(rewards.values()))
        done = self.time_s + 1e-9 >= self.config.episode_s
        self.step_metrics = {
            "time_s": self.time_s,
            "avg_delay_s": 10.0 - sum(rewards.values()),
            "queue_veh": 3.0 - sum(rewards.values()),
            "fuel_ml_s": 1.0,
            "in_network": 5.0,
            "loaded": float(10 * self.steps),
            "departed": float(10 * self.steps),
            "arrived": float(self.steps),  # the one trip per control step that close() writes
            "backlog": 0.0,
            "dropped": 0.0,
            "teleports": 0.0,
        }
        obs = self._obs()
        infos = {a: {} for a in AGENTS}
        if self.decision_every:
            for info in infos.values():
                info.update(had_choice=(self.steps - 1) % self.decision_every == 0, decision=self.steps % self.decision_every == 0)
        truncations = {a: done for a in AGENTS}
        if done:
            self.agents = []
        return obs, rewards, {a: False for a in AGENTS}, truncations, infos

    def close(self) -> None:
        if self.tripinfo_file is not None and self.time_losses:
            trips = "".join(
                f'<tripinfo id="t{k}" depart="{5 * k}" arrival="{5 * k + 5}" departDelay="0" timeLoss="{loss}"/>' for k, loss in enumerate(self.time_losses)
            )
            self.tripinfo_file.parent.mkdir(parents=True, exist_ok=True)
            self.tripinfo_file.write_text(f"<tripinfos>{trips}</tripinfos>")


class DyingSignalEnv(FakeSignalEnv):
    """Its process dies at the fourth control step, as a worker killed by the system would."""

    def step(self, actions: dict[str, int]):
        if self.steps == 3:
            import os

            os._exit(9)
        return super().step(actions)
