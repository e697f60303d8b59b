"""Run configurations: one typed object per run, validated once, saved as the run's ``config.json``.

* :class:`TrainConfig`: a training run (read from a TOML file, see ``experiments/configs/``);
* :class:`~sb3_tsc.runner.eval_config.EvalConfig`: one recorded evaluation episode of a controller
  or of trained learners (:mod:`~sb3_tsc.runner.eval_config`).

The command line takes its defaults from these classes, and ``reproduce`` builds the same objects.
"""

from __future__ import annotations

import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.controllers import check_warmup_controller
from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError, check_setting_types, reject_unknown_keys
from sb3_tsc.learners.config import LearnerConfig, PPOConfig
from sb3_tsc.scenario import ScenarioConfig
from sb3_tsc.wrappers import DEFAULT_SELF_WEIGHT, SCHEMES

SHARED = "shared"
LEARNER_MODES = ("independent", SHARED)
ALGORITHMS = ["dqn", "ppo"]
"""Algorithms a run may name (a new training mode adds its own: :func:`sb3_tsc.runner.modes.register_mode`)."""


@dataclass(frozen=True)
class TrainConfig:
    """A training run.

    Parameters
    ----------
    scheme:
        ``idql``, ``s2rl`` or ``s2r2l``.
    self_weight:
        S2R2L's weight n of the agent's own reward (thesis: 2).
    learners:
        ``independent`` (one DQN per agent, the thesis) or ``shared`` (one DQN for all agents,
        parameter sharing through SuperSuit).
    algorithm:
        ``dqn`` (the thesis: n-step Double DQN with prioritized replay, ``learner``) or ``ppo``
        (SB3's PPO per agent on the same decision points, ``ppo``; with ``shared``, one PPO for all).
    agent_id_feature:
        Shared mode only: append a one-hot agent id to every observation.
    episodes:
        Training episodes (thesis: 50).
    seed:
        Seeds learners, exploration and the SUMO seed of every episode.
    train_demand, eval_demand:
        Built-in schedules for training and evaluation.
    rows, cols:
        Built-in grid size.
    save_replay_buffers:
        Also checkpoint the replay buffers (needed for a resume identical to an uninterrupted run;
        16 x 1e5 transitions of up to 55 floats is several hundred MB).
    torch_threads:
        Threads per learner process (1: small batched MLP updates are far slower with more here).
    reward_scale:
        The learners see ``reward * reward_scale`` (thesis: 1, unscaled); logged reward sums and
        metrics are unscaled.
    sim_workers:
        Simulation worker processes K feeding the (independent) learners: K episodes run at once,
        each learner keeps one replay stream per worker, and every schedule counts transitions,
        so K only changes the wall time and the order in which experience arrives. 1 (default)
        runs one simulation. ``episodes`` must be a multiple of K.
    pipelined:
        Overlap simulation and learning (default): the simulations run in their own processes,
        and as soon as they return a control step the agents choose the next actions and the
        simulations go on while the learners store and learn from the step, so the actions come
        from the learners one learning update behind. False: one simulation in the learners'
        process, acting after learning (how runs saved without this setting trained; loops that
        cannot act ahead, PPO's, always run so).
    validation_every:
        Every this many training episodes, a greedy episode of the learners on the train demand
        with the run's validation seed (never the test demand): its network delay, trip delay,
        queue and throughput go to ``episodes.csv`` (``val_*``) and TensorBoard (``validation/*``),
        and the learners of the lowest validation trip delay are kept in ``best/`` in the run folder.
        0 (default) never validates.
    scenario:
        What to train on when it is not the built-in grid with ``train_demand``: your own SUMO
        files (``net``/``routes``/``sumocfg``), or the grid read another way (``reading``,
        ``demand_scale``, ``probabilities``). Saved with the run, so resuming and evaluating use it.
    env, learner:
        Environment and (DQN) learner settings.
    ppo:
        The PPO agents' settings (``algorithm = "ppo"``).
    """

    scheme: str = "s2r2l"
    self_weight: float = DEFAULT_SELF_WEIGHT
    learners: str = "independent"
    algorithm: str = "dqn"
    agent_id_feature: bool = False
    episodes: int = 50
    seed: int = 0
    train_demand: str = "train"
    eval_demand: str = "test"
    rows: int = 4
    cols: int = 4
    save_replay_buffers: bool = False
    torch_threads: int = 1
    reward_scale: float = 1.0
    sim_workers: int = 1
    pipelined: bool = True
    validation_every: int = 0
    scenario: ScenarioConfig | None = None
    env: EnvConfig = field(default_factory=EnvConfig)
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)

    def __post_init__(self) -> None:
        check_setting_types(self, "training")
        if not 0 <= self.seed < 2**32:
            raise ConfigError(f"seed={self.seed} is outside 0..{2**32 - 1}; give a non-negative seed")
        if self.agent_id_feature and self.learners != "shared":
            raise ConfigError("agent_id_feature (--agent-id) is for shared learners; add --learners shared or drop it")
        if isinstance(self.scenario, dict):
            object.__setattr__(self, "scenario", ScenarioConfig.from_dict(self.scenario))
        if self.scheme not in SCHEMES:
            raise ConfigError(f"unknown scheme '{self.scheme}'; choose one of {', '.join(SCHEMES)}")
        if self.learners not in LEARNER_MODES:
            raise ConfigError(f"unknown learner mode '{self.learners}'; choose one of {', '.join(LEARNER_MODES)}")
        if self.algorithm not in ALGORITHMS:
            raise ConfigError(f"unknown algorithm '{self.algorithm}'; choose one of {', '.join(ALGORITHMS)}")
        if self.episodes < 1:
            raise ConfigError(f"episodes={self.episodes} must be at least 1")
        if not self.reward_scale > 0:
            raise ConfigError(f"reward_scale={self.reward_scale} must be positive")
        if self.sim_workers < 1:
            raise ConfigError(f"sim_workers={self.sim_workers} must be at least 1")
        if not 1 <= self.torch_threads <= 256:
            raise ConfigError(f"torch_threads={self.torch_threads} is outside 1..256; give the number of threads torch may use (1 is fastest for small networks)")
        if self.validation_every < 0:
            raise ConfigError(f"validation_every={self.validation_every} is negative; give 0 (never) or a number of episodes")
        if self.sim_workers > 1:
            if self.learners != "independent":
                raise ConfigError("sim_workers > 1 works with independent learners only; set learners = 'independent' or sim_workers = 1")
            if self.episodes % self.sim_workers:
                raise ConfigError(f"episodes={self.episodes} is not a multiple of sim_workers={self.sim_workers}; K workers run K episodes at a time")
            if self.algorithm == "dqn" and not self.learner.per.enabled:
                raise ConfigError("sim_workers > 1 needs prioritized replay (per.enabled = true) to keep one replay stream per worker")
        check_warmup_controller(self.env.warmup_controller)
        if self.env.seed != EnvConfig().seed:
            raise ConfigError(
                f"[env] seed = {self.env.seed} is not used by a training: every episode's SUMO seed comes from the run's seed; "
                "set the top-level seed (train --seed) and drop it from [env]"
            )
        if not self.self_weight >= 0:
            raise ConfigError(f"self_weight={self.self_weight} is invalid; give a non-negative weight (thesis: 2)")

    @property
    def label(self) -> str:
        """How the run's learners are named in tables: the scheme, and the algorithm unless DQN."""
        return self.scheme if self.algorithm == "dqn" else f"{self.scheme}-{self.algorithm}"

    @property
    def control_steps_per_episode(self) -> int:
        t = self.env.timing.control_step_s
        return int(round((self.env.episode_s - self.env.warmup_s) / t))

    @property
    def never_learns(self) -> bool:
        """Independent learners that end the run before ``learning_starts`` (shared learners count
        one transition per agent, so the rule is theirs only)."""
        if self.algorithm == "ppo":
            return False  # PPO learns whenever a rollout fills, however late that is
        return self.learners != SHARED and self.learner.learning_starts >= self.episodes * self.control_steps_per_episode

    @property
    def planned_learning_steps(self) -> int:
        return max(1, self.episodes * self.control_steps_per_episode // self.learner.train_freq)

    @property
    def validation_seed(self) -> int:
        """The seed of every validation episode of the run (one demand draw, so validations compare)."""
        return int(np.random.SeedSequence([int(self.seed), 104729]).generate_state(1)[0] % (2**31 - 1))

    def learner_seed(self, index: int) -> int:
        """Seed of the ``index``-th learner (agents in the env's order; the shared learner is 0)."""
        return int(np.random.SeedSequence([int(self.seed), 7919, index]).generate_state(1)[0] % (2**31 - 1))

    def to_dict(self) -> dict[str, Any]:
        d = nested_to_dict(self, ("env", "learner", "ppo"))
        d["scenario"] = self.scenario.to_dict() if self.scenario is not None else None
        # left out at their defaults, so the saved configurations of DQN runs stay as they were
        if self.algorithm == "dqn":
            del d["algorithm"]
            if self.ppo == PPOConfig():
                del d["ppo"]
        return d

    def training_scenario(self) -> ScenarioConfig:
        """What the run trains on: its own scenario, or the built-in grid with the train demand."""
        if self.scenario is None:
            return ScenarioConfig(rows=self.rows, cols=self.cols, demand=self.train_demand)
        if self.scenario.uses_files or self.scenario.probabilities:
            return self.scenario
        return replace(self.scenario, rows=self.rows, cols=self.cols, demand=self.train_demand)

    def evaluation_scenario(self, demand: str | None = None) -> ScenarioConfig:
        """Where its learners are evaluated by default: the same files, or the same grid (read the
        same way) with ``demand`` (default ``eval_demand``); a run trained over randomised
        realities is evaluated on the scenario as it is (its reality, if any, kept)."""
        base = replace(self.training_scenario(), randomise=None)
        if base.uses_files:
            return base
        return replace(base, probabilities=None, demand=demand or self.eval_demand)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "TrainConfig":
        return nested_from_dict(cls, data, "training", {"env": EnvConfig, "learner": LearnerConfig, "ppo": PPOConfig})

    @classmethod
    def from_saved(cls, data: dict[str, Any]) -> "TrainConfig":
        """The configuration a run saved: settings added since take the behaviour it trained with
        (a resumed run goes on as it began)."""
        data = dict(data)
        if "pipelined" not in data and isinstance(data.get("sim_workers", 1), int):
            data["pipelined"] = data.get("sim_workers", 1) > 1  # K worker processes always overlapped
        return cls.from_dict(data)

    def with_overrides(self, **changes: Any) -> "TrainConfig":
        """A copy with top-level fields changed (None: unchanged) and ``env``/``learner``/``ppo`` merged.

        ``env``, ``learner`` and ``ppo`` are (partial, possibly nested) dicts, e.g.
        ``env={"timing": {"max_green_s": 40.0}}``.
        """
        env_changes = changes.pop("env", None)
        learner_changes = changes.pop("learner", None)
        ppo_changes = changes.pop("ppo", None)
        cfg = replace(self, **{k: v for k, v in changes.items() if v is not None})
        if env_changes:
            cfg = replace(cfg, env=EnvConfig.from_dict(merged(cfg.env.to_dict(), env_changes)))
        if learner_changes:
            cfg = replace(cfg, learner=LearnerConfig.from_dict(merged(cfg.learner.to_dict(), learner_changes)))
        if ppo_changes:
            cfg = replace(cfg, ppo=PPOConfig.from_dict(merged(cfg.ppo.to_dict(), ppo_changes)))
        return cfg



def nested_to_dict(config: Any, parts: tuple[str, ...]) -> dict[str, Any]:
    """``asdict`` of a run configuration, its sub-configurations in their own ``to_dict`` form."""
    d = asdict(config)
    for name in parts:
        d[name] = getattr(config, name).to_dict()
    return d


def nested_from_dict(cls: type, data: dict[str, Any], where: str, parts: dict[str, type]) -> Any:
    """``cls`` from a dict, unknown keys refused, the sub-dicts of ``parts`` built by their own ``from_dict``."""
    data = dict(data)
    reject_unknown_keys({f.name for f in fields(cls)}, data, where)
    for name, part in parts.items():
        if isinstance(data.get(name), dict):
            data[name] = part.from_dict(data[name])
    return cls(**data)


def merged(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``changes`` applied; nested dicts are merged key by key, not replaced."""
    out = dict(base)
    for key, value in changes.items():
        out[key] = merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def load_config(path: str | Path) -> TrainConfig:
    """Read a TOML training configuration.

    A file may start from another of its folder with ``base = "<name>"`` (without ``.toml``): the
    base's settings, then the file's own on top (tables merged key by key); bases may chain.
    """
    return TrainConfig.from_dict(_config_data(Path(path), ()))


def _config_data(path: Path, seen: tuple[Path, ...]) -> dict[str, Any]:
    """The settings of the configuration file ``path`` with its bases applied (``seen``: the files that name it)."""
    if not path.is_file():
        named = f" (the base of '{seen[-1]}')" if seen else ""
        raise ConfigError(f"config file '{path}'{named} does not exist; see experiments/configs/ for examples")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file '{path}' is not valid TOML ({exc})") from None
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str) or not base or "/" in base or base.endswith(".toml"):
        raise ConfigError(f"config file '{path}': base = {base!r} is not a configuration's name; write e.g. base = \"resco-dqn\" (a file of the same folder, without .toml)")
    base_path = (path.parent / f"{base}.toml").resolve()
    if base_path in seen or base_path == path.resolve():
        raise ConfigError(f"config file '{path}': base = \"{base}\" leads back to a file that names it; give a base that does not")
    return merged(_config_data(base_path, (*seen, path.resolve())), data)
