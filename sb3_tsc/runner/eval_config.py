"""The run configuration of one recorded evaluation episode: a rule-based controller on a
:class:`~sb3_tsc.scenario.ScenarioConfig` (the built-in grid or your own files), or the learners of
a training run (:meth:`EvalConfig.for_checkpoint`); saved as the run's ``config.json``."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_tsc.controllers import CONTROLLERS, check_warmup_controller
from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError, check_setting_types
from sb3_tsc.runner.config import TrainConfig, merged, nested_from_dict, nested_to_dict
from sb3_tsc.scenario import ScenarioConfig

CONTROLLER_NAMES = tuple(CONTROLLERS)
DEFAULT_COMPARE_SECONDS = 4000.0
"""Episode length of a comparison of controllers unless another is given."""


@dataclass(frozen=True)
class EvalConfig:
    """One recorded evaluation episode: a rule-based controller, or the learners of a checkpoint.

    Parameters
    ----------
    env:
        Episode length (``episode_s``), seed, timing and SUMO settings.
    scenario:
        What is simulated.
    controller:
        ``max-pressure`` (thesis equations 5.1-5.3 on edges), ``max-pressure-lane`` (on lanes: the
        stronger benchmark where approaches have turn lanes), ``fixed-time``, ``random``, or the
        network's own programs run by SUMO: ``sumo-static`` (as written), ``sumo-actuated`` or
        ``sumo-delay`` (its phases under SUMO's actuated or delay-based logic);
        ignored when ``checkpoint`` is set.
    cycle_s:
        Fixed-time cycle length; ``None``: each light's program cycle (the splits are always the
        program's).
    checkpoint:
        A checkpoint folder: evaluate its learners greedily (see :meth:`for_checkpoint`).
    label:
        Name of the run in its summary (default: the controller or the scheme).
    record_activations:
        Checkpoints only: save every agent's first-layer activations (for t-SNE).
    """

    env: EnvConfig = field(default_factory=EnvConfig)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    controller: str = "max-pressure"
    cycle_s: float | None = 60.0
    checkpoint: str | None = None
    label: str | None = None
    record_activations: bool = False

    def __post_init__(self) -> None:
        check_setting_types(self, "evaluation")
        if self.checkpoint is None and self.controller not in CONTROLLER_NAMES:
            raise ConfigError(f"unknown controller '{self.controller}'; choose one of {', '.join(CONTROLLER_NAMES)}")
        check_warmup_controller(self.env.warmup_controller)
        if self.cycle_s is not None and not self.cycle_s > 0:
            raise ConfigError(f"cycle_s={self.cycle_s} is not positive; give a cycle length > 0 s")
        if self.checkpoint is not None:
            object.__setattr__(self, "checkpoint", str(self.checkpoint))

    @property
    def name(self) -> str:
        return self.label or self.controller

    @classmethod
    def for_checkpoint(
        cls,
        checkpoint: str | Path,
        train: TrainConfig,
        demand: str | None = None,
        scenario: ScenarioConfig | None = None,
        env: dict[str, Any] | None = None,
        label: str | None = None,
        record_activations: bool = False,
    ) -> "EvalConfig":
        """Greedy evaluation of learners trained with ``train``.

        Parameters
        ----------
        checkpoint:
            The checkpoint folder.
        train:
            The training run's configuration (its environment and grid are the defaults).
        demand:
            Built-in schedule on the training grid (default: the run's ``eval_demand``, the test demand).
        scenario:
            Another scenario instead of the training one (``demand`` is then ignored); its agents
            and spaces must match the learners'.
        env:
            Changes to the training environment (e.g. ``{"episode_s": 4000, "seed": 11}``); the
            seed defaults to the training run's.
        label:
            Default: the scheme, with the algorithm beside it for other learners than DQN (``s2r2l-ppo``).
        """
        scenario = scenario or train.evaluation_scenario(demand)
        env_config = EnvConfig.from_dict(merged({**train.env.to_dict(), "seed": train.seed}, env or {}))
        return cls(env=env_config, scenario=scenario, checkpoint=str(checkpoint), label=label or train.label, record_activations=record_activations)

    def to_dict(self) -> dict[str, Any]:
        return nested_to_dict(self, ("env", "scenario"))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "EvalConfig":
        return nested_from_dict(cls, data, "evaluation", {"env": EnvConfig, "scenario": ScenarioConfig})
