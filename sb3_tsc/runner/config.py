"""One configuration object per training run, read from a TOML file and saved beside the run."""

from __future__ import annotations

import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError, reject_unknown_keys
from sb3_tsc.learners import LearnerConfig

LEARNER_MODES = ("independent", "shared")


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
        runs the simulation in the learners' process. ``episodes`` must be a multiple of K.
    env, learner:
        Environment and learner settings.
    """

    scheme: str = "s2r2l"
    self_weight: float = 2.0
    learners: str = "independent"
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
    env: EnvConfig = field(default_factory=EnvConfig)
    learner: LearnerConfig = field(default_factory=LearnerConfig)

    def __post_init__(self) -> None:
        from wrappers import SCHEMES

        if self.scheme not in SCHEMES:
            raise ConfigError(f"unknown scheme '{self.scheme}'; choose one of {', '.join(SCHEMES)}")
        if self.learners not in LEARNER_MODES:
            raise ConfigError(f"unknown learner mode '{self.learners}'; choose one of {', '.join(LEARNER_MODES)}")
        if self.episodes < 1:
            raise ConfigError(f"episodes={self.episodes} must be at least 1")
        if not self.reward_scale > 0:
            raise ConfigError(f"reward_scale={self.reward_scale} must be positive")
        if self.sim_workers < 1:
            raise ConfigError(f"sim_workers={self.sim_workers} must be at least 1")
        if self.sim_workers > 1:
            if self.learners != "independent":
                raise ConfigError("sim_workers > 1 works with independent learners only; set learners = 'independent' or sim_workers = 1")
            if self.episodes % self.sim_workers:
                raise ConfigError(f"episodes={self.episodes} is not a multiple of sim_workers={self.sim_workers}; K workers run K episodes at a time")
            if not self.learner.per.enabled:
                raise ConfigError("sim_workers > 1 needs prioritized replay (per.enabled = true) to keep one replay stream per worker")
        if not self.self_weight >= 0:
            raise ConfigError(f"self_weight={self.self_weight} is invalid; give a non-negative weight (thesis: 2)")

    @property
    def control_steps_per_episode(self) -> int:
        t = self.env.timing.control_step_s
        return int(round((self.env.episode_s - self.env.warmup_s) / t))

    @property
    def planned_learning_steps(self) -> int:
        return max(1, self.episodes * self.control_steps_per_episode // self.learner.train_freq)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["env"] = self.env.to_dict()
        d["learner"] = self.learner.to_dict()
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "TrainConfig":
        data = dict(data)
        reject_unknown_keys({f.name for f in fields(cls)}, data, "training")
        env = data.pop("env", {})
        learner = data.pop("learner", {})
        return cls(
            env=EnvConfig.from_dict(env) if isinstance(env, dict) else env,
            learner=LearnerConfig.from_dict(learner) if isinstance(learner, dict) else learner,
            **data,
        )

    def with_overrides(self, **changes: Any) -> "TrainConfig":
        """A copy with top-level fields or ``env``/``learner`` sub-dicts changed."""
        env_changes = changes.pop("env", None)
        learner_changes = changes.pop("learner", None)
        cfg = replace(self, **{k: v for k, v in changes.items() if v is not None})
        if env_changes:
            cfg = replace(cfg, env=EnvConfig.from_dict({**cfg.env.to_dict(), **env_changes}))
        if learner_changes:
            cfg = replace(cfg, learner=LearnerConfig.from_dict({**cfg.learner.to_dict(), **learner_changes}))
        return cfg


def load_config(path: str | Path) -> TrainConfig:
    """Read a TOML training configuration."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file '{path}' does not exist; see experiments/configs/ for examples")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file '{path}' is not valid TOML ({exc})") from None
    return TrainConfig.from_dict(data)
