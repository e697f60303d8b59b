"""How a run trains: one :class:`TrainingMode`, chosen once from the configuration.

Training is {independent, shared} x {DQN, PPO}; each pair is a mode in a registry keyed by
(algorithm, learners). The mode knows how its learners are built and which SB3 class loads them,
which loop trains them, how they act greedily (evaluation and validation), whether the agents'
observations are padded alike, and the learner names of a checkpoint. Training, evaluation,
validation, the env factory and checkpoints ask the mode instead of testing strings; a new
algorithm or mode is a subclass and one :func:`register_mode` call.

The loop is named by an entry point (``"module:function"``) resolved when training starts, as
Gymnasium's registry names envs: the loops import the modules that ask the mode (checkpoints, the
env factory, validation), so this module cannot import them.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any, Callable

from sb3_tsc.errors import ConfigError
from sb3_tsc.runner.config import ALGORITHMS, SHARED, TrainConfig
from sb3_tsc.runner.eval_config import EvalConfig

ALGORITHM_KEY = "algorithm"
"""Runner-state key naming the learners' algorithm (absent in the checkpoints of DQN runs)."""
Acting = Callable[[dict[str, Any]], dict[str, int]]
"""Observations per agent -> stage request per agent."""


class TrainingMode:
    """How one (algorithm, learners) pair trains, loads and acts; subclass it for a new mode.

    Class attributes
    ----------------
    algorithm, learners:
        The configuration values the mode serves (``TrainConfig.algorithm`` / ``.learners``).
    shared:
        One learner (named ``"shared"``) acts for every agent, on observations padded alike.
    pads_training_stack:
        The training env stack itself pads the observations (a lockstep loop steps it as it is).
    records_algorithm:
        The runner state names the algorithm (DQN checkpoints predate the key and leave it out).
    loop:
        What trains the mode: ``(run, learner_factory) -> episode summaries``, or its entry point.
    """

    algorithm: str = "dqn"
    learners: str = "independent"
    shared: bool = False
    pads_training_stack: bool = False
    records_algorithm: bool = True
    loop: str | Callable[..., list[dict[str, Any]]] = ""

    def train(self, run: Any, learner_factory: Callable[..., Any]) -> list[dict[str, Any]]:
        """Train ``run`` (a :class:`~sb3_tsc.runner.context.TrainingRun`) from its next episode."""
        loop = self.loop
        if isinstance(loop, str):
            module, _, name = loop.partition(":")
            loop = getattr(importlib.import_module(module), name)
        return loop(run, learner_factory)

    @property
    def model_class(self) -> type:
        """The SB3 class whose ``load`` reads the mode's learner files."""
        raise NotImplementedError

    def blank_learner(self, index: int, spaces: tuple[Any, Any], config: TrainConfig, network: dict[str, Any]) -> Any:
        """A learner as training built it (same seed), for weights to be loaded into.

        Parameters
        ----------
        index:
            Its position among the learners (its seed's index).
        spaces:
            Its (observation, action) space.
        config:
            The run's configuration.
        network:
            The network settings its saved file describes (they win over ``config``'s).
        """
        raise NotImplementedError

    def greedy(self, learners: dict[str, Any], agents: list[str], config: TrainConfig, seed: int) -> Acting:
        """How ``learners`` (learner name -> model) act in an evaluation or validation episode of ``seed``."""
        raise NotImplementedError

    def learner_names(self, agents: list[str]) -> list[str]:
        """The learners of a checkpoint (``learners/<name>.zip``)."""
        return [SHARED] if self.shared else list(agents)

    def learner_spaces(self, spaces: dict[str, tuple[Any, Any]]) -> dict[str, tuple[Any, Any]]:
        """Learner name -> (observation, action) space, from the agents' spaces (padded alike when shared)."""
        return {SHARED: next(iter(spaces.values()))} if self.shared else dict(spaces)

    def by_agent(self, learners: dict[str, Any], agents: list[str]) -> dict[str, Any]:
        """Agent -> the learner that acts for it."""
        return {a: learners[SHARED] for a in agents} if self.shared else dict(learners)

    def state_tags(self) -> dict[str, str]:
        """What a runner state records of the mode."""
        return {"mode": self.learners, **({ALGORITHM_KEY: self.algorithm} if self.records_algorithm else {})}

    def check_resume(self, state: dict[str, Any], checkpoint: Path) -> None:
        """Refuse a checkpoint of another algorithm."""
        saved = state.get(ALGORITHM_KEY, "dqn")
        if saved != self.algorithm:
            raise ConfigError(f"checkpoint '{checkpoint}' holds {saved.upper()} learners, not {self.algorithm.upper()} ones; resume it with algorithm = '{saved}'")

    def check_evaluation(self, config: EvalConfig) -> None:
        """Refuse evaluation settings the mode's learners cannot serve."""


class DQNMode(TrainingMode):
    """n-step Double DQN with prioritized replay (thesis): one per agent, in lockstep."""

    records_algorithm = False
    loop = "sb3_tsc.runner.lockstep:train_lockstep"

    @property
    def model_class(self) -> type:
        from sb3_tsc.learners import PrioritizedDQN

        return PrioritizedDQN

    def blank_learner(self, index: int, spaces: tuple[Any, Any], config: TrainConfig, network: dict[str, Any]) -> Any:
        from sb3_tsc.learners import PrioritizedDQN, SpacesOnlyEnv, thesis_policy_kwargs

        lc = config.learner
        policy = {**thesis_policy_kwargs(lc.first_layer, lc.hidden, lc.dropout, lc.optimizer, lc.optimizer_kwargs, lc.dropout_at), **network}
        seed = None if self.shared else config.learner_seed(index)  # the shared learner is seeded by its loop (see shared_model)
        return PrioritizedDQN("MlpPolicy", SpacesOnlyEnv(*spaces), learner=lc, seed=seed, beta_anneal_steps=config.planned_learning_steps, policy_kwargs=policy)

    def greedy(self, learners: dict[str, Any], agents: list[str], config: TrainConfig, seed: int) -> Acting:
        from sb3_tsc.learners import BatchedGreedy

        return BatchedGreedy(learners).act


class SharedDQNMode(DQNMode):
    """One DQN for every agent (parameter sharing), trained by SB3's own ``learn``."""

    learners = SHARED
    shared = True
    loop = "sb3_tsc.runner.shared:train_shared"

    def greedy(self, learners: dict[str, Any], agents: list[str], config: TrainConfig, seed: int) -> Acting:
        from sb3_tsc.learners import SharedGreedy

        return SharedGreedy(learners[SHARED], agents).act


class PPOMode(TrainingMode):
    """SB3's PPO per agent on the same decision points, in the same lockstep loop as DQN."""

    algorithm = "ppo"
    loop = "sb3_tsc.runner.policy_gradient:train_ppo"

    @property
    def model_class(self) -> type:
        from stable_baselines3 import PPO

        return PPO

    def blank_learner(self, index: int, spaces: tuple[Any, Any], config: TrainConfig, network: dict[str, Any]) -> Any:
        from sb3_tsc.learners import make_ppo

        return make_ppo(*spaces, config.ppo, config.learner_seed(index))

    def greedy(self, learners: dict[str, Any], agents: list[str], config: TrainConfig, seed: int) -> Acting:
        from sb3_tsc.learners import evaluation_acting

        return evaluation_acting(self.by_agent(learners, agents), config.ppo.evaluation_actions, seed)

    def check_evaluation(self, config: EvalConfig) -> None:
        if config.record_activations:
            raise ConfigError("record_activations reads the DQN learners' first layer; evaluate a PPO checkpoint without it")


class SharedPPOMode(PPOMode):
    """One PPO for every agent on padded observations, each agent with its own rollouts."""

    learners = SHARED
    shared = True
    pads_training_stack = True


MODES: dict[tuple[str, str], TrainingMode] = {}
"""(algorithm, learners) -> its mode."""


def register_mode(mode: TrainingMode) -> TrainingMode:
    """Make ``mode`` the one of its (algorithm, learners) pair; a new algorithm becomes a valid
    ``TrainConfig.algorithm``."""
    MODES[(mode.algorithm, mode.learners)] = mode
    if mode.algorithm not in ALGORITHMS:
        ALGORITHMS.append(mode.algorithm)
    return mode


def find_mode(algorithm: str, learners: str) -> TrainingMode:
    """The mode of an (algorithm, learners) pair."""
    try:
        return MODES[(algorithm, learners)]
    except KeyError:
        known = ", ".join(f"{a}/{lr}" for a, lr in MODES)
        raise ConfigError(f"no training mode for algorithm '{algorithm}' with learners '{learners}'; known: {known}") from None


def training_mode(config: TrainConfig) -> TrainingMode:
    """The mode a training configuration runs in."""
    return find_mode(config.algorithm, config.learners)


def saved_mode(state: dict[str, Any]) -> TrainingMode:
    """The mode a checkpoint's runner state was written in."""
    return find_mode(state.get(ALGORITHM_KEY, "dqn"), state.get("mode", "independent"))


for _mode in (DQNMode(), SharedDQNMode(), PPOMode(), SharedPPOMode()):
    register_mode(_mode)
