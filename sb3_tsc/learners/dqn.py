"""n-step Double DQN with prioritized replay, as a subclass of Stable-Baselines3's ``DQN``.

What SB3 already does is kept: the n-step returns (``NStepReplayBuffer``), the target network
and its hard update every ``target_update_interval`` steps, gradient clipping, saving and loading.
The subclass changes three hooks:

* ``train``: Double DQN targets (the online network, with dropout off, picks the next action and
  the target network values it), an importance-weighted MSE (or Huber) loss, and priority updates
  after every gradient step;
* ``_on_step``: epsilon follows ``max(decay ** t, final)`` with t counted in control steps,
  learning steps or episodes (see :class:`~sb3_tsc.learners.config.ExplorationConfig`);
* ``act``: a fast single-observation epsilon-greedy action for the lockstep runner.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.logger import Logger
from torch.nn import functional as F

from sb3_tsc.learners.buffers import PrioritizedNStepReplayBuffer, SharedPrioritizedBuffer
from sb3_tsc.learners.config import LearnerConfig
from sb3_tsc.learners.policies import thesis_policy_kwargs


class SpacesOnlyEnv(gym.Env):
    """Carries an agent's spaces so SB3 can build a learner; the runner steps the real env."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed=None, options=None):
        raise RuntimeError("SpacesOnlyEnv is not steppable; the multi-agent runner feeds the learner")

    def step(self, action):
        raise RuntimeError("SpacesOnlyEnv is not steppable; the multi-agent runner feeds the learner")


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
        self.step_hook = None
        self.per_rng = np.random.default_rng(seed)
        per = learner.per
        buffer_kwargs: dict[str, Any] = {}
        buffer_class = None
        n_steps = learner.n_steps
        if per.enabled:
            buffer_class = SharedPrioritizedBuffer if shared_buffer else PrioritizedNStepReplayBuffer
            buffer_kwargs = {"n_steps": learner.n_steps, "gamma": learner.gamma, "alpha": per.alpha, "priority_eps": per.priority_eps}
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
                learner.first_layer, learner.hidden, learner.dropout, learner.optimizer, learner.optimizer_kwargs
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
        hook = getattr(self, "step_hook", None)
        if hook is not None:  # set by the shared-learner runner: the control step is complete here
            hook()

    def on_episode_end(self) -> None:
        """Advance the episode count (the clock of ``unit='episodes'``)."""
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

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "step_hook"]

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

    def act(self, observation: np.ndarray, deterministic: bool = False) -> int:
        """Epsilon-greedy action for one observation (greedy when ``deterministic``)."""
        if not deterministic and np.random.rand() < self.exploration_rate:
            return int(self.action_space.sample())
        return int(self.q_values(observation[None])[0].argmax())

    # -- fitting ----------------------------------------------------------------------------------
    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        prioritized = self.learner_config.per.enabled
        beta = self.beta
        losses, td_abs, q_mean = [], [], []
        for _ in range(gradient_steps):
            if prioritized:
                data = self.replay_buffer.sample_prioritized(batch_size, beta, self.per_rng)
                weights = data.weights
            else:
                data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
                weights = th.ones_like(data.rewards)
            discounts = data.discounts if data.discounts is not None else self.gamma
            with th.no_grad():
                next_target = self.q_net_target(data.next_observations)
                if self.learner_config.double_q:
                    # the online network picks the next action, without dropout
                    self.q_net.set_training_mode(False)
                    next_actions = self.q_net(data.next_observations).argmax(dim=1, keepdim=True)
                    self.q_net.set_training_mode(True)
                    next_q = next_target.gather(1, next_actions)
                else:
                    next_q = next_target.max(dim=1, keepdim=True).values
                target = data.rewards + (1.0 - data.dones) * discounts * next_q
            current_all = self.q_net(data.observations)
            current = current_all.gather(1, data.actions.long())
            if self.learner_config.loss == "mse":
                elementwise = (current - target).pow(2)
            else:
                elementwise = F.smooth_l1_loss(current, target, reduction="none")
            loss = (weights * elementwise).mean()
            self.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
            td = (current - target).detach().abs().cpu().numpy().ravel()
            if prioritized:
                self.replay_buffer.update_priorities(data.indices, td)
            losses.append(loss.item())
            td_abs.append(float(td.mean()))
            q_mean.append(float(current_all.detach().mean()))
        self.policy.set_training_mode(False)  # dropout only in the fitting pass
        self._n_updates += gradient_steps
        self.learning_steps += 1
        self.exploration_rate = self.learner_config.exploration.epsilon(self.schedule_clock())
        self.stats = {
            "loss": float(np.mean(losses)),
            "td_error_abs": float(np.mean(td_abs)),
            "q_mean": float(np.mean(q_mean)),
            "per_beta": beta if prioritized else float("nan"),
        }
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", self.stats["loss"])

    # -- lockstep use -----------------------------------------------------------------------------
    def use_streams(self, streams: int) -> None:
        """Keep ``streams`` separate n-step streams in the replay buffer, one per simulation worker.

        The buffer's capacity is split evenly between the streams and sampled jointly by priority
        (:class:`SharedPrioritizedBuffer`); n-step returns never cross from one stream to another.
        """
        if streams == 1 or (isinstance(self.replay_buffer, SharedPrioritizedBuffer) and self.replay_buffer.n_envs == streams):
            return
        if not self.learner_config.per.enabled:
            raise ValueError("several experience streams need prioritized replay (per.enabled = true)")
        if self.replay_buffer.size() > 0:
            raise ValueError("the replay buffer already holds transitions of another stream layout")
        # the n-step and PER settings SB3 built the single-stream buffer with
        self.replay_buffer = SharedPrioritizedBuffer(
            self.buffer_size, self.observation_space, self.action_space, self.device, n_envs=streams, **self.replay_buffer_kwargs
        )

    def observe(
        self,
        obs: np.ndarray,
        action: int,
        reward: float,
        next_obs: np.ndarray,
        truncated: bool,
        terminated: bool = False,
        stream: int = 0,
    ) -> None:
        """Store one transition and run SB3's per-step bookkeeping and training schedule.

        A truncated step (time limit) is stored as ``done`` with ``TimeLimit.truncated`` set, so
        SB3 bootstraps it instead of treating it as terminal. ``stream`` is the simulation worker
        the transition came from (see :meth:`use_streams`); every schedule counts transitions, so
        K workers give the same learning per transition as one.
        """
        done = terminated or truncated
        infos = [{"TimeLimit.truncated": truncated and not terminated}]
        buffer = self.replay_buffer.buffers[stream] if isinstance(self.replay_buffer, SharedPrioritizedBuffer) else self.replay_buffer
        buffer.add(
            obs[None], next_obs[None], np.array([[action]]), np.array([reward], dtype=np.float32), np.array([done]), infos
        )
        self.num_timesteps += 1
        self._on_step()
        if self.num_timesteps >= self.learning_starts and self.num_timesteps % self.train_freq.frequency == 0:
            self.train(self.gradient_steps, self.batch_size)


def make_learner(
    observation_space: gym.Space,
    action_space: gym.Space,
    learner: LearnerConfig,
    seed: int,
    beta_anneal_steps: int,
) -> PrioritizedDQN:
    """One agent's learner, ready for :meth:`PrioritizedDQN.observe`."""
    model = PrioritizedDQN("MlpPolicy", SpacesOnlyEnv(observation_space, action_space), learner=learner, seed=seed, beta_anneal_steps=beta_anneal_steps)
    model.set_logger(Logger(folder=None, output_formats=[]))
    model.policy.set_training_mode(False)
    return model
