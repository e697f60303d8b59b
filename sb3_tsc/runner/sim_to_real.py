"""Moving policies trained in simulation to a "real" network, one real episode at a time.

Read top to bottom (:func:`fine_tune`):

    evaluate the policies in "real": the curve's point 0 (zero-shot transfer)
    for each of R rounds:
        deploy the policies in "real" for one episode, parameters fixed, actions sampled
        per agent: fit the real action-value critic to that episode's returns
        the samples to learn from:
            real-only:  that real episode's decisions
            importance: N simulated episodes of the same policies (thesis 6.3 to 6.6),
                        sim_workers of them at once in their own processes
        per agent: update the policy from the samples, each weighted by its importance ratio
          and its real advantage, clipped and stopped at the trust range
        evaluate the policies in "real": the curve's point r

Named choices (the thesis leaves them open): the real episode samples its actions (it is the
data of the real policy's advantage), with a generator seeded by the episode's seed, as every
episode here; the evaluation episodes act as ``ppo.evaluation_actions`` says; the samples' advantages are standardised per update, as
PPO does; returns after an episode's last decision are cut (no bootstrap); the simulator samples
with the policy of the round's start, so the ratio starts at 1 and the trust range bounds how
far a round moves; the evaluation episodes use their own seeds and are not data.
The updates are those of :mod:`sb3_tsc.learners.importance`; the episodes are recorded decision by
decision by :mod:`sb3_tsc.runner.decisions`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from sb3_tsc.errors import ConfigError, check_setting_types, reject_unknown_keys
from sb3_tsc.learners.importance import fit_real_critic, importance_update, real_advantages
from sb3_tsc.metrics import write_json
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.decisions import Decisions, play, simulate
from sb3_tsc.runner.envs import EnvFactory

METHODS = ("zero-shot", "real-only", "importance")


def real_evaluation_seed(seed: int) -> int:
    """The episode seed of every "real" evaluation of a run with ``seed`` (apart from the
    seeds of training, validation and the real and simulated data episodes)."""
    return 1_000_003 * (int(seed) + 1) + 7


@dataclass(frozen=True)
class FineTuneConfig:
    """How policies trained in simulation are fine-tuned for "real".

    Parameters
    ----------
    method:
        ``zero-shot`` (no update), ``real-only`` (learn from the real episodes alone) or
        ``importance`` (learn from simulated episodes weighted by the importance ratio).
    real_episodes:
        R, the real episodes used.
    sim_episodes:
        N, simulated episodes per round (``importance``).
    sim_workers:
        Simulated episodes run at once, each in its own process (1: one after the other; the
        decisions are the same either way).
    gamma:
        Discount per control step of the real returns.
    clip_range, target_kl, epochs, batch_size, learning_rate:
        The importance-sampled update (:func:`~sb3_tsc.learners.importance.importance_update`).
    critic_hidden, critic_epochs:
        The real critic (:func:`~sb3_tsc.learners.importance.fit_real_critic`).
    seed:
        Seed of the episodes, critics and minibatches.
    """

    method: str = "importance"
    real_episodes: int = 3
    sim_episodes: int = 2
    sim_workers: int = 1
    gamma: float = 0.99
    clip_range: float = 0.2
    target_kl: float | None = 0.02
    epochs: int = 10
    batch_size: int = 64
    learning_rate: float = 3e-4
    critic_hidden: tuple[int, ...] = (64, 64)
    critic_epochs: int = 100
    seed: int = 0

    def __post_init__(self) -> None:
        check_setting_types(self, "fine_tune")
        object.__setattr__(self, "critic_hidden", tuple(int(h) for h in self.critic_hidden))
        if self.method not in METHODS:
            raise ConfigError(f"unknown fine-tuning method '{self.method}'; choose one of {', '.join(METHODS)}")
        for name in ("real_episodes", "sim_episodes", "sim_workers", "epochs", "batch_size", "critic_epochs"):
            if getattr(self, name) < (0 if name == "real_episodes" else 1):
                raise ConfigError(f"fine_tune setting {name}={getattr(self, name)} is too small; give a positive count")
        if not 0.0 < self.gamma <= 1.0 or self.clip_range <= 0 or self.learning_rate <= 0:
            raise ConfigError("fine_tune settings gamma (0, 1], clip_range and learning_rate must be positive")
        if self.seed < 0:
            raise ConfigError(f"fine_tune setting seed={self.seed} is negative; give a seed >= 0")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["critic_hidden"] = list(self.critic_hidden)
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "FineTuneConfig":
        reject_unknown_keys({f for f in cls.__dataclass_fields__}, data, "fine_tune")
        return cls(**data)


def update_policies(policies: dict[str, Any], real: dict[str, Decisions], samples: dict[str, Decisions], config: FineTuneConfig, round_seed: int) -> dict[str, dict[str, float]]:
    """Per agent: fit the real critic on ``real``, then update its policy from ``samples``."""
    stats = {}
    for k, (a, policy) in enumerate(policies.items()):
        r, s = real[a], samples[a]
        if len(r.actions) < 2 or len(s.actions) < 2:
            continue  # an agent that never had a choice has nothing to learn from
        n_actions = int(policy.action_space.n)
        critic = fit_real_critic(np.stack(r.obs), np.array(r.actions), r.returns(), n_actions, config.critic_hidden, config.critic_epochs, seed=round_seed + k)
        obs, actions = np.stack(s.obs), np.array(s.actions)
        advantages = real_advantages(critic, policy, obs, actions)
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        result = importance_update(
            policy, obs, actions, np.array(s.log_prob), advantages, config.clip_range, config.target_kl,
            config.epochs, config.batch_size, config.learning_rate, seed=round_seed + k,
        )  # fmt: skip
        stats[a] = asdict(result)
    return stats


def fine_tune(
    policies: dict[str, Any],
    train_cfg: TrainConfig,
    sim_scenario: Any,
    real_scenario: Any,
    env_cfg: Any,
    config: FineTuneConfig,
    out_dir: str | Path,
    factory: EnvFactory | None = None,
) -> list[dict[str, Any]]:
    """Fine-tune ``policies`` (agent -> SB3 ActorCriticPolicy, changed in place) for ``real_scenario``;
    return the curve: the "real" evaluation summary after 0..R real episodes.

    Parameters
    ----------
    policies:
        The policies trained in simulation.
    train_cfg:
        Their training configuration (scheme and weights of the env stack).
    sim_scenario, real_scenario:
        The simulator and the stand-in for reality (a ``reality`` scenario).
    env_cfg:
        Environment settings of every episode.
    config:
        The method and its settings.
    out_dir:
        Every episode's run folder, the per-round update statistics and the curve.
    """
    factory = factory or EnvFactory()
    out = Path(out_dir)
    base = real_evaluation_seed(config.seed)  # the data episodes' seeds follow it
    curve = []

    def evaluate(round_: int) -> None:
        sampled = train_cfg.ppo.evaluation_actions == "sampled"  # as the agents are evaluated elsewhere
        summary, _ = play(policies, train_cfg, real_scenario, env_cfg, out / f"round{round_}" / "evaluation", f"{config.method} after {round_}", base, sampled, config.gamma, factory)
        curve.append({"real_episodes": round_, **summary})
        write_json(out / "curve.json", {"config": config.to_dict(), "curve": curve})

    evaluate(0)
    rounds = 0 if config.method == "zero-shot" else config.real_episodes
    for r in range(1, rounds + 1):
        folder = out / f"round{r}"
        _, real = play(policies, train_cfg, real_scenario, env_cfg, folder / "real", "real episode", base + 100 * r, True, config.gamma, factory)
        if config.method == "real-only":
            samples = real
        else:
            samples = {a: Decisions() for a in policies}
            jobs = [(folder / f"sim{n}", base + 100 * r + 1 + n) for n in range(config.sim_episodes)]
            for simulated in simulate(policies, train_cfg, sim_scenario, env_cfg, jobs, config.gamma, config.sim_workers, factory):
                for a, d in simulated.items():
                    samples[a].extend(d)
        stats = update_policies(policies, real, samples, config, base + r)
        write_json(folder / "update.json", stats)
        th.save({a: p.state_dict() for a, p in policies.items()}, folder / "policies.pt")
        evaluate(r)
    return curve
