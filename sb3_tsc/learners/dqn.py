"""n-step Double DQN with prioritized replay, as a subclass of Stable-Baselines3's ``DQN``.

What SB3 already does is kept: the n-step returns (``NStepReplayBuffer``), the target network
and its hard update every ``target_update_interval`` steps, saving and loading.
The subclass changes SB3's documented hooks only:

* ``train``: Double DQN targets (the online network, with dropout off, picks the next action and
  the target network values it), an importance-weighted MSE (or Huber) loss, and priority updates
  after every gradient step; its pieces (:meth:`PrioritizedDQN.sample_replay`, :func:`td_targets`,
  :func:`weighted_loss`, :meth:`PrioritizedDQN.end_learning_step`) also serve
  :func:`~sb3_tsc.learners.batched_update.train_together`, which trains many learners at once;
* ``_on_step``: epsilon follows ``max(decay ** t, final)`` with t counted in control steps,
  learning steps or episodes (see :class:`~sb3_tsc.learners.config.ExplorationConfig`);
* ``predict``: epsilon-greedy through :func:`~sb3_tsc.learners.acting.epsilon_greedy`.

SB3's ``learn`` drives it in the shared-policy mode; :class:`~sb3_tsc.learners.lockstep.LockstepLearner`
drives one per agent in the lockstep runner.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import DQN
from torch.nn import functional as F

from sb3_tsc.learners.acting import epsilon_greedy
from sb3_tsc.learners.buffers import PrioritizedNStepReplayBuffer, SharedPrioritizedBuffer
from sb3_tsc.learners.config import LearnerConfig
from sb3_tsc.learners.policies import thesis_policy_kwargs


class PrioritizedDQN(DQN):
    """SB3 ``DQN`` with Double DQN targets, prioritized n-step replay and the thesis's epsilon.

    Parameters
    ----------
    policy, env:
        As for ``DQN``.
    learner:
        The learner's hyperparameters; they fill in ``DQN``'s own arguments.
    beta_anneal_steps:
        Learning steps over which the PER exponent beta rises to its final value.
    shared_buffer:
        Use :class:`SharedPrioritizedBuffer` (one stream per sub-env, parameter sharing).
    seed:
        Seed of SB3 and of the PER sampler.
    """

    def __init__(
        self,
        policy: Any,
        env: Any,
        learner: LearnerConfig | None = None,
        beta_anneal_steps: int = 10_000,
        shared_buffer: bool = False,
        seed: int | None = None,
        device: str = "cpu",
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        learner = learner or LearnerConfig()
        self.learner_config = learner
        self.beta_anneal_steps = max(int(beta_anneal_steps), 1)
        self.learning_steps = 0
        self.episodes_done = 0
        self.stats: dict[str, float] = {}
        self.per_rng = np.random.default_rng(seed)
        per = learner.per
        buffer_kwargs: dict[str, Any] = {}
        buffer_class = None
        n_steps = learner.n_steps
        if per.enabled or learner.decisions == "choice_points":  # this buffer gathers decisions; sampled uniformly without PER
            buffer_class = SharedPrioritizedBuffer if shared_buffer else PrioritizedNStepReplayBuffer
            buffer_kwargs = {
                "n_steps": learner.n_steps,
                "gamma": learner.gamma,
                "alpha": per.alpha if per.enabled else 0.0,
                "priority_eps": per.priority_eps,
                "decision_points": learner.decisions == "choice_points",
            }
            n_steps = 1  # the buffer class is given explicitly; SB3 takes n from its kwargs
        args = dict(
            learning_rate=learner.learning_rate,
            buffer_size=learner.buffer_size,
            learning_starts=learner.learning_starts,
            batch_size=learner.batch_size,
            gamma=learner.gamma,
            train_freq=learner.train_freq,
            gradient_steps=learner.gradient_steps,
            target_update_interval=learner.target_update_interval,
            max_grad_norm=learner.max_grad_norm,
            exploration_initial_eps=1.0,
            exploration_final_eps=learner.exploration.final,
            replay_buffer_class=buffer_class,
            replay_buffer_kwargs=buffer_kwargs or None,
            n_steps=n_steps,
            policy_kwargs=thesis_policy_kwargs(
                learner.first_layer, learner.hidden, learner.dropout, learner.optimizer, learner.optimizer_kwargs, learner.dropout_at
            ),
        )
        args.update(kwargs)
        super().__init__(policy, env, seed=seed, device=device, _init_setup_model=_init_setup_model, **args)
        self.exploration_rate = learner.exploration.epsilon(0)

    # -- schedules --------------------------------------------------------------------------------
    @property
    def beta(self) -> float:
        per = self.learner_config.per
        frac = min(1.0, self.learning_steps / self.beta_anneal_steps)
        return per.beta_initial + frac * (per.beta_final - per.beta_initial)

    def schedule_clock(self) -> int:
        """t of the epsilon schedule, in the configured unit."""
        unit = self.learner_config.exploration.unit
        if unit == "control_steps":
            return self._n_calls
        if unit == "learning_steps":
            return self.learning_steps
        return self.episodes_done

    def _on_step(self) -> None:
        super()._on_step()  # counts the step, syncs the target network on SB3's schedule
        self.exploration_rate = self.learner_config.exploration.epsilon(self.schedule_clock())

    def on_episode_end(self) -> None:
        """Advance the episode count (the clock of ``unit='episodes'``); its driver calls it."""
        self.episodes_done += 1
        self.exploration_rate = self.learner_config.exploration.epsilon(self.schedule_clock())

    def load_replay_buffer(self, path, truncate_last_traj: bool = True) -> None:
        """SB3's loader, also for the shared learner's buffer (which is not an SB3 ReplayBuffer)."""
        from stable_baselines3.common.save_util import load_from_pkl

        buffer = load_from_pkl(path, self.verbose)
        if isinstance(buffer, SharedPrioritizedBuffer):
            self.replay_buffer = buffer
            return
        super().load_replay_buffer(path, truncate_last_traj)

    # -- acting -----------------------------------------------------------------------------------
    def q_values(self, observations: np.ndarray) -> np.ndarray:
        """Q-values of a batch of observations, dropout off."""
        if self.q_net.training:  # only between a fitting pass and its end; never when acting
            self.q_net.set_training_mode(False)
        with th.inference_mode():
            obs = th.from_numpy(np.ascontiguousarray(observations, dtype=np.float32)).to(self.device)
            return self.q_net(obs.reshape(-1, *self.observation_space.shape)).cpu().numpy()

    def first_layer_activations(self, observations: np.ndarray) -> np.ndarray:
        """Output of the first layer and its ReLU (dropout off) for a batch of observations."""
        if self.q_net.training:
            self.q_net.set_training_mode(False)
        with th.inference_mode():
            obs = th.from_numpy(np.ascontiguousarray(observations, dtype=np.float32)).to(self.device)
            return self.q_net.features_extractor(obs.reshape(-1, *self.observation_space.shape)).cpu().numpy()

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        """SB3's ``predict``: greedy, or epsilon-greedy unless ``deterministic``."""
        greedy, state = self.policy.predict(observation, state, episode_start, deterministic=True)
        if deterministic:
            return greedy, state
        actions = np.asarray(greedy)
        return epsilon_greedy(actions.reshape(-1), self.exploration_rate, self.action_space).reshape(actions.shape), state

    # -- fitting ----------------------------------------------------------------------------------
    def sample_replay(self, batch_size: int, beta: float) -> tuple[Any, th.Tensor]:
        """A batch from the replay buffer and its importance weights (ones without PER).

        Parameters
        ----------
        batch_size:
            Transitions in the batch.
        beta:
            PER exponent of the importance weights (unused without PER).
        """
        if self.learner_config.per.enabled:
            data = self.replay_buffer.sample_prioritized(batch_size, beta, self.per_rng)
            return data, data.weights
        if hasattr(self.replay_buffer, "sample_prioritized"):  # decisions without PER: alpha 0 is uniform
            data = self.replay_buffer.sample_prioritized(batch_size, 0.0, self.per_rng)
        else:
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
        return data, th.ones_like(data.rewards)

    def bootstrap_discounts(self, data: Any) -> th.Tensor | float:
        """Discount of each transition's bootstrap: the n-step buffer's, or gamma for one-step replay."""
        return data.discounts if data.discounts is not None else self.gamma

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        prioritized = self.learner_config.per.enabled
        beta = self.beta
        losses, td_abs, q_mean = [], [], []
        for _ in range(gradient_steps):
            data, weights = self.sample_replay(batch_size, beta)
            with th.no_grad():
                next_target = self.q_net_target(data.next_observations)
                next_online = None
                if self.learner_config.double_q:
                    # the online network picks the next action, without dropout
                    self.q_net.set_training_mode(False)
                    next_online = self.q_net(data.next_observations)
                    self.q_net.set_training_mode(True)
                target = td_targets(data.rewards, data.dones, self.bootstrap_discounts(data), next_target, next_online)
            current_all = self.q_net(data.observations)
            current = current_all.gather(-1, data.actions.long())
            loss = weighted_loss(current, target, weights, self.learner_config.loss)
            self.policy.optimizer.zero_grad()
            loss.backward()
            if math.isfinite(self.max_grad_norm):  # inf: no clipping (the thesis)
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
            td = (current - target).detach().abs().cpu().numpy().ravel()
            if prioritized:
                self.replay_buffer.update_priorities(data.indices, td)
            losses.append(loss.item())
            td_abs.append(float(td.mean()))
            q_mean.append(float(current_all.detach().mean()))
        self.policy.set_training_mode(False)  # dropout only in the fitting pass
        self.end_learning_step(gradient_steps, losses, td_abs, q_mean, beta)

    def end_learning_step(self, gradient_steps: int, losses: list[float], td_abs: list[float], q_mean: list[float], beta: float) -> None:
        """Count a learning step and record its statistics.

        Parameters
        ----------
        gradient_steps:
            Gradient steps it took.
        losses, td_abs, q_mean:
            Per gradient step: the weighted loss, the mean |TD error| and the mean Q-value of the batch.
        beta:
            The PER exponent it sampled with.
        """
        self._n_updates += gradient_steps
        self.learning_steps += 1
        self.exploration_rate = self.learner_config.exploration.epsilon(self.schedule_clock())
        self.stats = {
            "loss": float(np.mean(losses)),
            "td_error_abs": float(np.mean(td_abs)),
            "q_mean": float(np.mean(q_mean)),
            "per_beta": beta if self.learner_config.per.enabled else float("nan"),
        }
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", self.stats["loss"])


def td_targets(
    rewards: th.Tensor, dones: th.Tensor, discounts: th.Tensor | float, next_q_target: th.Tensor, next_q_online: th.Tensor | None = None
) -> th.Tensor:
    """n-step targets ``r + (1 - done) * discount * Q_target(s', a')``, actions on the last axis.

    Parameters
    ----------
    rewards, dones, discounts:
        Per transition (``(..., batch, 1)``); ``discounts`` may be one number.
    next_q_target:
        Target network's Q-values of the next observations (``(..., batch, actions)``).
    next_q_online:
        The online network's (dropout off): Double DQN takes its greedy action a'. None: a' is
        the target network's own greedy action (plain DQN).
    """
    if next_q_online is not None:
        next_q = next_q_target.gather(-1, next_q_online.argmax(dim=-1, keepdim=True))
    else:
        next_q = next_q_target.max(dim=-1, keepdim=True).values
    return rewards + (1.0 - dones) * discounts * next_q


def weighted_loss(current: th.Tensor, target: th.Tensor, weights: th.Tensor, loss: str) -> th.Tensor:
    """Importance-weighted mean of the elementwise MSE or Huber loss over the last two axes (batch, 1).

    Parameters
    ----------
    current, target, weights:
        Q(s, a), its target and the importance weight of each transition (``(..., batch, 1)``).
    loss:
        ``mse`` or ``huber``.
    """
    if loss == "mse":
        elementwise = (current - target).pow(2)
    else:
        elementwise = F.smooth_l1_loss(current, target, reduction="none")
    return (weights * elementwise).mean(dim=(-2, -1))
