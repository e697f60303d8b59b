"""Hyperparameters of the learners, validated once: the DQN agents (thesis Tables 2 and 3) and the
PPO agents (:class:`PPOConfig`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from sb3_tsc.errors import ConfigError, check_setting_types, reject_unknown_keys

EPSILON_UNITS = ("control_steps", "learning_steps", "episodes")
DECISIONS = ("choice_points", "every_step")
"""What a stored transition is: from one point where the agent has a choice to the next (thesis
Algorithm 8: the policy is asked only past the minimum green and before the maximum), or every
control step whatever the timing rules did with the request."""


@dataclass(frozen=True)
class ExplorationConfig:
    """epsilon = max(decay ** t, final) (thesis Table 3: 0.995 and 0.05).

    ``unit`` says what t counts, per agent:

    * ``control_steps`` (default; Algorithm 7 advances t every control step): epsilon reaches
      0.05 after 598 control steps, about 50 simulated minutes, well inside the first 20000 s
      episode (3940 control steps);
    * ``learning_steps``: t advances once per learning step (every ``train_freq`` control steps),
      so exploration lasts 16 times longer, about 2.4 thesis episodes;
    * ``episodes``: t advances once per episode; after the thesis's 50 episodes epsilon is still
      0.995 ** 50 = 0.78, so the agents would explore for the whole training.
    """

    decay: float = 0.995
    final: float = 0.05
    unit: str = "control_steps"

    def __post_init__(self) -> None:
        check_setting_types(self, "learner.exploration")
        if not 0 < self.decay <= 1:
            raise ConfigError(f"exploration decay {self.decay} is outside (0, 1]")
        if not 0 <= self.final <= 1:
            raise ConfigError(f"exploration final {self.final} is outside [0, 1]")
        if self.unit not in EPSILON_UNITS:
            raise ConfigError(f"unknown exploration unit '{self.unit}'; choose one of {', '.join(EPSILON_UNITS)}")

    def epsilon(self, t: int) -> float:
        return max(self.decay ** t, self.final)


@dataclass(frozen=True)
class PERConfig:
    """Proportional prioritized replay. alpha from thesis Table 3; beta and eps are not given there:
    beta starts at 0.4 and rises linearly to 1 over the planned learning steps (Schaul et al.)."""

    alpha: float = 1.0
    beta_initial: float = 0.4
    beta_final: float = 1.0
    priority_eps: float = 1e-6
    enabled: bool = True

    def __post_init__(self) -> None:
        check_setting_types(self, "learner.per")
        if self.alpha < 0 or not 0 <= self.beta_initial <= 1 or not 0 <= self.beta_final <= 1:
            raise ConfigError("PER needs alpha >= 0 and beta values in [0, 1]")


@dataclass(frozen=True)
class LearnerConfig:
    """One agent's n-step Double DQN with prioritized replay.

    Units: ``train_freq``, ``learning_starts`` and ``target_update_interval`` count the agent's
    control steps (one transition per control step). The thesis's learning step of 16 x 5 s is
    ``train_freq = 16``; its target update cycle C = 100 is read as 100 control steps. The
    defaults are Tables 2 and 3: no gradient clipping (``max_grad_norm = inf``), dropout on the
    input features (``dropout_at = "input"``), and transitions between decision points
    (``decisions = "choice_points"``, see :data:`DECISIONS`): a forced step (minimum green, the
    switch at maximum green) is not stored as the agent's choice, its reward is discounted into
    the transition of the decision before it, and n-step returns count decisions. The schedules
    (``train_freq``, ``learning_starts``, target sync, epsilon) still count control steps.

    ``batched_updates`` (independent learners in lockstep only; no effect on the shared learner):
    the learners due to learn at a control step learn together once all of them have stored it,
    networks of equal hidden layers in one batched gradient step
    (:func:`~sb3_tsc.learners.batched_update.train_together`). Each learner's samples, dropout
    masks, optimizer state and priorities stay its own and come in the same order, so the result
    is that of learning one after another up to float rounding, not bit for bit. On by default
    (16 small networks learn several times faster together); false: one after another, in the
    order of operations of runs recorded before it became the default.
    """

    batch_size: int = 64
    buffer_size: int = 100_000
    n_steps: int = 16
    gamma: float = 0.99
    learning_rate: float = 1e-4
    optimizer: str = "sgd"
    optimizer_kwargs: dict[str, Any] = field(default_factory=dict)
    train_freq: int = 16
    gradient_steps: int = 1
    learning_starts: int = 256
    target_update_interval: int = 100
    loss: str = "mse"
    max_grad_norm: float = float("inf")
    first_layer: int = 64
    hidden: tuple[int, ...] = (32,)
    dropout: float = 0.4
    dropout_at: str = "input"
    double_q: bool = True
    decisions: str = "choice_points"
    batched_updates: bool = True
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)
    per: PERConfig = field(default_factory=PERConfig)

    def __post_init__(self) -> None:
        check_setting_types(self, "learner", infinite_ok=("max_grad_norm",))
        if not all(isinstance(h, int) and not isinstance(h, bool) and h >= 1 for h in self.hidden):
            raise ConfigError(f"learner hidden={list(self.hidden)} must list layer sizes >= 1, e.g. hidden = [32]")
        for name in ("batch_size", "buffer_size", "n_steps", "train_freq", "gradient_steps", "target_update_interval"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"learner {name}={getattr(self, name)} must be at least 1")
        if self.learning_starts < 0:
            raise ConfigError("learner learning_starts must be >= 0")
        if not 0 < self.gamma <= 1:
            raise ConfigError(f"learner gamma={self.gamma} is outside (0, 1]")
        if self.learning_rate <= 0:
            raise ConfigError(f"learner learning_rate={self.learning_rate} is not positive")
        if self.loss not in ("mse", "huber"):
            raise ConfigError(f"unknown loss '{self.loss}'; choose mse or huber")
        if not 0 <= self.dropout < 1:
            raise ConfigError(f"dropout {self.dropout} is outside [0, 1)")
        if self.dropout_at not in ("input", "hidden"):
            raise ConfigError(f"unknown dropout_at '{self.dropout_at}'; choose input (thesis Table 2) or hidden")
        if self.decisions not in DECISIONS:
            raise ConfigError(f"unknown decisions '{self.decisions}'; choose one of {', '.join(DECISIONS)}")
        if not self.max_grad_norm > 0:
            raise ConfigError(f"learner max_grad_norm={self.max_grad_norm} must be positive; use inf for no clipping (the thesis)")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "LearnerConfig":
        data = dict(data)
        _reject_unknown(cls, data, "learner")
        exploration = data.pop("exploration", {})
        per = data.pop("per", {})
        if isinstance(exploration, dict):
            _reject_unknown(ExplorationConfig, exploration, "learner.exploration")
            exploration = ExplorationConfig(**exploration)
        if isinstance(per, dict):
            _reject_unknown(PERConfig, per, "learner.per")
            per = PERConfig(**per)
        if isinstance(data.get("hidden"), (list, tuple)):  # anything else is refused in __post_init__
            data["hidden"] = tuple(data["hidden"])
        return cls(exploration=exploration, per=per, **data)


def _reject_unknown(cls: type, data: dict[str, Any], where: str) -> None:
    reject_unknown_keys({f.name for f in fields(cls)}, data, where)


EVALUATION_ACTIONS = ("sampled", "most_likely")
"""How PPO agents act when evaluated (see :class:`PPOConfig`)."""


@dataclass(frozen=True)
class PPOConfig:
    """One agent's PPO (SB3's ``PPO``), fed one transition per decision of the agent.

    The defaults are SB3's, except where a 2-stage agent deciding every 5-60 s asks otherwise
    (``n_steps``, ``ent_coef``).

    Parameters
    ----------
    n_steps:
        Decisions per rollout per agent and simulation: the agent learns when a stream's rollout
        buffer holds this many (SB3: 2048 env steps; a 20000 s episode gives an agent a few
        thousand decisions, so 256 updates it several times per episode).
    batch_size:
        Minibatch size of the update (``n_steps`` should be a multiple of it).
    n_epochs:
        Passes over the rollout per update.
    learning_rate:
        Adam's step size.
    gamma:
        Discount per control step (5 s); a transition spanning k control steps is discounted by
        ``gamma ** k``.
    gae_lambda:
        GAE's trace decay, applied per decision.
    clip_range:
        PPO's clip of the probability ratio.
    ent_coef:
        Entropy bonus (SB3: 0): keeps both stages likely while the value function is still poor.
    vf_coef:
        Weight of the value loss.
    max_grad_norm:
        Gradient clipping norm.
    target_kl:
        Stop an update's epochs early when the approximate KL divergence exceeds 1.5 x this
        (None: never).
    net_arch:
        Hidden layer sizes of the policy and of the value network (separate networks, tanh).
    evaluation_actions:
        How the agents act in validation and evaluation: ``sampled`` from their policy (seeded
        per episode; the policy as it was trained) or its ``most_likely`` action. A policy short
        of convergence can be a much worse controller through its most likely actions alone.
    """

    n_steps: int = 256
    batch_size: int = 64
    n_epochs: int = 10
    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    target_kl: float | None = None
    net_arch: tuple[int, ...] = (64, 64)
    evaluation_actions: str = "sampled"

    def __post_init__(self) -> None:
        check_setting_types(self, "ppo")
        if self.evaluation_actions not in EVALUATION_ACTIONS:
            raise ConfigError(f"unknown ppo evaluation_actions '{self.evaluation_actions}'; choose one of {', '.join(EVALUATION_ACTIONS)}")
        if not all(isinstance(h, int) and not isinstance(h, bool) and h >= 1 for h in self.net_arch):
            raise ConfigError(f"ppo net_arch={list(self.net_arch)} must list layer sizes >= 1, e.g. net_arch = [64, 64]")
        if self.n_steps < 2 or self.batch_size < 2:
            raise ConfigError(f"ppo n_steps={self.n_steps} and batch_size={self.batch_size} must be at least 2")
        if self.n_epochs < 1:
            raise ConfigError(f"ppo n_epochs={self.n_epochs} must be at least 1")
        if not 0 < self.gamma <= 1 or not 0 <= self.gae_lambda <= 1:
            raise ConfigError(f"ppo gamma={self.gamma} must be in (0, 1] and gae_lambda={self.gae_lambda} in [0, 1]")
        for name in ("learning_rate", "clip_range", "max_grad_norm"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"ppo {name}={getattr(self, name)} must be positive")
        if self.ent_coef < 0 or self.vf_coef < 0:
            raise ConfigError(f"ppo ent_coef={self.ent_coef} and vf_coef={self.vf_coef} must be >= 0")
        if self.target_kl is not None and not self.target_kl > 0:
            raise ConfigError(f"ppo target_kl={self.target_kl} must be positive; leave it out for no early stop")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["net_arch"] = list(self.net_arch)
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "PPOConfig":
        data = dict(data)
        _reject_unknown(cls, data, "ppo")
        if isinstance(data.get("net_arch"), (list, tuple)):  # anything else is refused in __post_init__
            data["net_arch"] = tuple(data["net_arch"])
        return cls(**data)
