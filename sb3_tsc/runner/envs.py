"""The one place where a run's env stack is built.

    scenario -> env -> scheme -> monitor -> reward scale     training (:meth:`EnvFactory.training`)
    scenario -> env -> scheme [-> padding]                  greedy evaluation of learners
    scenario -> env                                         rule-based controllers

* env: :class:`~sb3_tsc.env.TrafficSignalEnv` (or any ParallelEnv class handed to the factory),
  with Max Pressure as its warm-up controller, and the detector faults of the scenario's reality
  as its ``EnvConfig.sensing`` (:func:`env_config_for`);
* scheme: IDQL / S2RL / S2R2L observations and rewards (:mod:`sb3_tsc.wrappers`);
* monitor: :class:`~sb3_tsc.runner.monitor.EpisodeMonitor` (episode seeds, metrics, summary);
* reward scale: :class:`~sb3_tsc.wrappers.ScaledRewards`, above the monitor so that logged reward
  sums stay unscaled;
* the shared-policy mode pads every agent to the largest observation (and may append a one-hot
  agent id) with SuperSuit, and :func:`shared_vec_env` turns the stack into an SB3 VecEnv with
  one sub-env per agent.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable

from pettingzoo import ParallelEnv

from sb3_tsc.controllers import check_warmup_controller, make_controller
from sb3_tsc.env import EnvConfig, SensingNoise, TrafficSignalEnv
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.modes import training_mode
from sb3_tsc.runner.monitor import EpisodeMonitor
from sb3_tsc.scenario import ScenarioConfig
from sb3_tsc.wrappers import ScaledRewards, apply_scheme


def scale_rewards(env: ParallelEnv, scale: float) -> ParallelEnv:
    """``env`` with every reward multiplied by ``scale`` (unchanged when ``scale`` is 1)."""
    return env if scale == 1.0 else ScaledRewards(env, scale)


def pad_for_sharing(env: ParallelEnv, agent_id_feature: bool) -> ParallelEnv:
    """SuperSuit: pad every agent to the largest observation and action space (an agent with fewer
    stages reads the extra actions as its stage 0), optionally append a one-hot agent id."""
    import supersuit

    env = supersuit.pad_action_space_v0(supersuit.pad_observations_v0(env))
    if agent_id_feature:
        env = supersuit.agent_indicator_v0(env, type_only=False)
    return env


def shared_vec_env(env: ParallelEnv, agent_id_feature: bool):
    """The SB3 VecEnv of the shared-policy mode: one sub-env per agent, stepped together."""
    import supersuit

    vec = supersuit.pettingzoo_env_to_vec_env_v1(pad_for_sharing(env, agent_id_feature))
    return supersuit.concat_vec_envs_v1(vec, 1, num_cpus=0, base_class="stable_baselines3")


NAMED_WARMUP = "named"
"""The factory's default warm-up: the controller the env settings name."""


def named_warmup(config: EnvConfig) -> Any:
    """The warm-up controller ``config.warmup_controller`` names (None without a warm-up)."""
    if config.warmup_s <= 0:
        return None
    check_warmup_controller(config.warmup_controller)
    return make_controller(config.warmup_controller)


def as_scenario(scenario: Any) -> Any:
    """A scenario object from a :class:`ScenarioConfig` (other scenario objects pass through)."""
    return scenario.build() if isinstance(scenario, ScenarioConfig) else scenario


def env_config_for(scenario: Any, config: EnvConfig) -> EnvConfig:
    """``config`` with the sensing of the scenario's reality, if it has one with detector faults:
    the one place where the reality's sensing settings become the env's.

    Parameters
    ----------
    scenario:
        A :class:`ScenarioConfig` or a scenario object (its ``reality``, if any, is read).
    config:
        The run's env settings.
    """
    reality = getattr(scenario, "reality", None)
    settings = reality.sensing_settings() if reality is not None else None
    if settings is None:
        return config
    sensing = SensingNoise(**settings)
    if config.sensing is not None and config.sensing != sensing:
        raise ConfigError(
            f"the env's sensing {config.sensing.to_dict()} and the scenario reality's {sensing.to_dict()} "
            "both set the detector faults; keep one (drop [env.sensing] or the reality's miss_rate/count_noise_sd)"
        )
    return replace(config, sensing=sensing)


@dataclass
class TrainingStack:
    """The layers of a training env; ``top`` is what the learners step."""

    base: Any
    scheme: ParallelEnv
    monitor: EpisodeMonitor
    top: ParallelEnv

    def spaces(self) -> dict[str, tuple[Any, Any]]:
        """Agent -> (observation space, action space) as the learners see them."""
        return {a: (self.top.observation_space(a), self.top.action_space(a)) for a in self.base.possible_agents}

    def close(self) -> None:
        self.top.close()


@dataclass(frozen=True)
class EnvFactory:
    """Builds every env stack of a run.

    Parameters
    ----------
    env_class:
        Called as ``env_class(scenario, config, work_dir=..., warmup_controller=..., tripinfo=...)``;
        a ParallelEnv with the attributes the runner reads (``neighbours``, ``step_metrics``,
        ``episode_seed``, ``time_s``). Tests hand in a fake env without SUMO.
    warmup_controller:
        Makes the controller that runs the warm-up (default: the one the env settings name,
        ``EnvConfig.warmup_controller``); None for none.
    """

    env_class: Callable[..., Any] = TrafficSignalEnv
    warmup_controller: Callable[[], Any] | None | str = NAMED_WARMUP

    def env(self, scenario: Any, config: EnvConfig, work_dir: str | Path | None = None, tripinfo: bool = True) -> Any:
        """The simulation env alone (rule-based controllers)."""
        if self.warmup_controller == NAMED_WARMUP:
            warmup = named_warmup(config)
        else:
            warmup = self.warmup_controller() if self.warmup_controller is not None else None
        return self.env_class(as_scenario(scenario), env_config_for(scenario, config), work_dir=work_dir, warmup_controller=warmup, tripinfo=tripinfo)

    def training(self, config: TrainConfig, work_dir: str | Path, scenario: Any = None, first_episode: int = 0) -> TrainingStack:
        """The training stack in ``work_dir/sumo``; the scenario defaults to the run's grid and train demand."""
        scenario = scenario if scenario is not None else config.training_scenario()
        base = self.env(scenario, config.env, Path(work_dir) / "sumo", tripinfo=False)
        scheme = apply_scheme(base, config.scheme, config.self_weight)
        monitor = EpisodeMonitor(scheme, config.seed, first_episode)
        top = scale_rewards(monitor, config.reward_scale)
        if training_mode(config).pads_training_stack:
            top = pad_for_sharing(top, config.agent_id_feature)  # a lockstep loop steps it as it is
        return TrainingStack(base, scheme, monitor, top)

    def evaluation(self, train: TrainConfig, scenario: Any, config: EnvConfig, work_dir: str | Path) -> ParallelEnv:
        """What trained learners see when evaluated: their scheme (and the shared mode's padding)."""
        env = apply_scheme(self.env(scenario, config, work_dir, tripinfo=True), train.scheme, train.self_weight)
        return pad_for_sharing(env, train.agent_id_feature) if training_mode(train).shared else env


def make_env(
    scenario: Any,
    config: EnvConfig | None = None,
    work_dir: str | Path | None = None,
    tripinfo: bool = True,
    warmup_controller: Any = None,
) -> TrafficSignalEnv:
    """A :class:`~sb3_tsc.env.TrafficSignalEnv`, warmed up by Max Pressure unless told otherwise.

    Parameters
    ----------
    scenario:
        A ``GridScenario``, ``FileScenario`` or :class:`ScenarioConfig` (its reality's detector
        faults become the env's sensing).
    config:
        Environment settings (default :class:`~sb3_tsc.env.EnvConfig`).
    work_dir:
        Folder for generated inputs and SUMO's output (default: a temporary folder).
    tripinfo:
        Write SUMO's trip output (for trip-level delay).
    warmup_controller:
        Controller of the warm-up (default: the one ``config.warmup_controller`` names).
    """
    config = config or EnvConfig()
    warmup = warmup_controller if warmup_controller is not None else named_warmup(config)
    return TrafficSignalEnv(as_scenario(scenario), env_config_for(scenario, config), work_dir=work_dir, warmup_controller=warmup, tripinfo=tripinfo)
