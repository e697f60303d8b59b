"""One learning step of many independent learners at once, their Q-networks stacked.

A :class:`~sb3_tsc.learners.dqn.PrioritizedDQN` of Table 2 fits a batch with a few small matrix
products, so 16 learners training one after another spend most of a learning step in torch's
per-call overhead. :func:`train_together` gives every learner the learning step its own ``train``
would give it, but computes the forward and backward passes of all learners whose Q-networks have
the same hidden layers together, one batched matrix product per layer over a stacked first axis
(:mod:`~sb3_tsc.learners.stacked`); networks with other numbers of inputs or actions (on the
grid: agents with other numbers of neighbours; on other networks: lights with other lanes or
phases) stack padded with zeros, their padded actions left out of every target:

* each learner samples its own batch from its own buffer with its own generator; batches that do
  not depend on the last gradient step's priorities (uniform replay) are drawn up front, learner
  by learner, so that SB3's uniform sampler reads numpy's global generator in the sequential order;
* dropout masks are drawn up front as well, learner by learner and gradient step by gradient step,
  from torch's global generator as CPU dropout draws them (:func:`~sb3_tsc.learners.stacked.draw_dropout_masks`), and are
  multiplied in at the dropout layers of the fitting pass; the target network and the online
  network's next-action pass run without dropout, as in ``train``;
* targets and losses are :func:`~sb3_tsc.learners.dqn.td_targets` and
  :func:`~sb3_tsc.learners.dqn.weighted_loss`, the functions ``train`` uses;
* each learner's gradients are clipped at its own ``max_grad_norm``, written into its parameters'
  ``.grad``, and its own optimizer steps (:mod:`~sb3_tsc.learners.optimizers`), so optimizer
  states (and checkpoints) stay each learner's;
* priorities, counters, statistics and logger records are set by the learner's own methods.

A learner whose network holds other layers, or that lives on another device, trains through its
own ``train`` at its place in the order. The result equals the sequential one up to float
rounding (a batched product adds in another order), not bit for bit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np
import torch as th

from sb3_tsc.learners.config import LearnerConfig
from sb3_tsc.learners.dqn import PrioritizedDQN, td_targets, weighted_loss
from sb3_tsc.learners.optimizers import clip_per_learner, step_optimizers
from sb3_tsc.learners.stacked import (
    Signature,
    draw_dropout_masks,
    dropout_widths,
    network_structure,
    padded_stack,
    stack_key,
    stack_parameters,
    stacked_forward,
)

GRID_INPUT_SIZES = (33, 44, 44, 33, 44, 55, 55, 44, 44, 55, 55, 44, 33, 44, 44, 33)
"""S2R2L input sizes of the 4 x 4 grid's agents, row by row: 11 values per own or neighbouring light."""


@dataclass
class _Plan:
    """A learner's learning step in preparation: what must be drawn before any group trains."""

    model: PrioritizedDQN
    beta: float
    masks: list[list[th.Tensor]]  # per gradient step, per dropout layer
    batches: list[tuple[Any, th.Tensor]]  # per gradient step when drawn up front (uniform replay)
    losses: list[float] = field(default_factory=list)
    td_abs: list[float] = field(default_factory=list)
    q_mean: list[float] = field(default_factory=list)

    def batch(self, step: int) -> tuple[Any, th.Tensor]:
        """The batch of gradient step ``step`` and its importance weights."""
        if self.batches:
            return self.batches[step]
        return self.model.sample_replay(self.model.batch_size, self.beta)  # by the priorities of the last step


def stack_signature(model: PrioritizedDQN) -> Signature | None:
    """The model's network signature if it can train stacked with others; None otherwise."""
    if model.device.type != "cpu":  # other devices draw dropout masks with other kernels
        return None
    try:
        signature = network_structure(model.q_net)[0]
        return signature if network_structure(model.q_net_target)[0] == signature else None
    except ValueError:
        return None


def _prepare(model: PrioritizedDQN, signature: Signature) -> _Plan:
    """Start the model's learning step as ``train`` starts it, and draw what follows its order."""
    model._update_learning_rate(model.policy.optimizer)  # SB3's schedule hook, as train calls it
    beta = model.beta
    widths = dropout_widths(signature)
    masks, batches = [], []
    for _ in range(model.gradient_steps):
        if not model.learner_config.per.enabled:
            batches.append(model.sample_replay(model.batch_size, beta))
        masks.append(draw_dropout_masks(widths, model.batch_size))
    return _Plan(model, beta, masks, batches)


def train_together(models: Sequence[PrioritizedDQN]) -> None:
    """One learning step of each model, as ``model.train(model.gradient_steps, model.batch_size)``.

    The result is that of calling each model's ``train`` in the given order (up to float
    rounding, see the module doc); random draws come from the same generators in the same order.

    Parameters
    ----------
    models:
        The learners due to learn, in the order they would train one after another.
    """
    groups: dict[tuple, list[_Plan]] = {}
    for model in models:
        signature = stack_signature(model)
        if signature is None:
            model.train(model.gradient_steps, model.batch_size)  # now, so its draws keep their place
            continue
        config = model.learner_config
        key = (stack_key(signature), model.batch_size, model.gradient_steps, config.loss, config.double_q)
        groups.setdefault(key, []).append(_prepare(model, signature))
    for (signature, _batch_size, gradient_steps, loss, double_q), plans in groups.items():
        _train_group(plans, signature, gradient_steps, loss, double_q)


def _train_group(plans: list[_Plan], key: Signature, gradient_steps: int, loss: str, double_q: bool) -> None:
    """The gradient steps of learners of one :func:`~sb3_tsc.learners.stacked.stack_key`, batch
    size, loss and target rule."""
    models = [plan.model for plan in plans]
    own_parameters = [network_structure(m.q_net)[1] for m in models]
    inputs = [params[0][0].shape[1] for params in own_parameters]
    actions = [params[-1][0].shape[0] for params in own_parameters]
    width, choices = max(inputs), max(actions)
    pad_in = width if min(inputs) < width else None
    pad_out = choices if min(actions) < choices else None
    # Q-values of padded actions: never a best next action (-inf), no part of a learner's mean Q
    padded_actions = th.arange(choices).view(1, 1, -1) >= th.tensor(actions).view(-1, 1, 1) if pad_out else None
    target_parameters = stack_parameters([m.q_net_target for m in models], inputs=pad_in, outputs=pad_out)  # synced in _on_step only
    max_norms = th.tensor([m.max_grad_norm for m in models], dtype=th.float32)
    for step in range(gradient_steps):
        batches = [plan.batch(step) for plan in plans]
        data = [b[0] for b in batches]
        obs = padded_stack([d.observations.float().flatten(1) for d in data], width)  # as the network's Flatten
        next_obs = padded_stack([d.next_observations.float().flatten(1) for d in data], width)
        rewards = th.stack([d.rewards for d in data])
        # a one-step buffer has no discounts: gamma, as a float32 number like the tensor train multiplies by
        discounts = th.stack([th.as_tensor(m.bootstrap_discounts(d), dtype=th.float32).expand_as(d.rewards) for m, d in zip(models, data)])
        online = stack_parameters([m.q_net for m in models], requires_grad=True, inputs=pad_in, outputs=pad_out)  # the optimizers moved them
        with th.no_grad():
            next_target = stacked_forward(key, target_parameters, next_obs)
            next_online = stacked_forward(key, online, next_obs) if double_q else None
            if padded_actions is not None:
                next_target = next_target.masked_fill(padded_actions, -math.inf)
                next_online = next_online.masked_fill(padded_actions, -math.inf) if double_q else None
            target = td_targets(rewards, th.stack([d.dones for d in data]), discounts, next_target, next_online)
        masks = [padded_stack(layer, max(m.shape[-1] for m in layer)) for layer in zip(*(plan.masks[step] for plan in plans))]
        current_all = stacked_forward(key, online, obs, masks)
        current = current_all.gather(-1, th.stack([d.actions.long() for d in data]))
        losses = weighted_loss(current, target, th.stack([b[1] for b in batches]), loss)
        flat = [t for pair in online for t in pair]
        # learners are independent: the gradient of the sum with respect to row g is learner g's own
        grads = th.autograd.grad(losses.sum(), flat)
        clip_per_learner(grads, max_norms)  # padded rows and columns have zero gradients
        for k, params in enumerate(own_parameters):
            for (weight, bias), grad_weight, grad_bias in zip(params, grads[0::2], grads[1::2]):
                # each learner's own rows and columns (all of them when nothing is padded: no copy)
                weight.grad = grad_weight[k, : weight.shape[0], : weight.shape[1]].contiguous()
                bias.grad = grad_bias[k, : bias.shape[0]]
        step_optimizers([m.policy.optimizer for m in models])
        td = (current - target).detach().abs().cpu().numpy().reshape(len(models), -1)
        loss_values = losses.detach().tolist()
        if padded_actions is None:
            q_means = current_all.detach().mean(dim=(1, 2)).tolist()
        else:
            q_means = [float(current_all[k, :, :n].detach().mean()) for k, n in enumerate(actions)]
        for k, plan in enumerate(plans):
            if plan.model.learner_config.per.enabled:
                plan.model.replay_buffer.update_priorities(data[k].indices, td[k])
            plan.losses.append(loss_values[k])
            plan.td_abs.append(float(td[k].mean()))
            plan.q_mean.append(q_means[k])
    for plan in plans:
        plan.model.end_learning_step(gradient_steps, plan.losses, plan.td_abs, plan.q_mean, plan.beta)


def time_rounds(
    config: LearnerConfig | None = None,
    input_sizes: Sequence[int] = GRID_INPUT_SIZES,
    actions: int = 2,
    rounds: int = 30,
    transitions: int = 2000,
    seed: int = 0,
) -> dict[str, float]:
    """Median wall time of one learning round of all learners: one after another and together.

    Parameters
    ----------
    config:
        Learner settings (default: thesis Tables 2 and 3, batch size 64).
    input_sizes:
        Observation size of each learner (default: the 4 x 4 grid's S2R2L agents).
    actions:
        Stages per agent.
    rounds:
        Timed rounds of each kind, after one untimed round of each.
    transitions:
        Random transitions stored in each learner's buffer first.
    seed:
        Seed of the learners and the transitions.

    Returns ``sequential_ms``, ``batched_ms`` and their ratio ``speedup``.
    """
    import gymnasium as gym

    from sb3_tsc.learners.lockstep import LockstepLearner, make_learner

    config = replace(config or LearnerConfig(), learning_starts=10**12)  # stored, not learned from, while filling
    rng = np.random.default_rng(seed)
    models = []
    for k, size in enumerate(input_sizes):
        space = gym.spaces.Box(0.0, 1.0, (size,), np.float32)
        feeder = LockstepLearner(make_learner(space, gym.spaces.Discrete(actions), config, seed + k, 10_000))
        for _ in range(transitions):
            obs, next_obs = rng.random(size, dtype=np.float32), rng.random(size, dtype=np.float32)
            feeder.store(obs, int(rng.integers(actions)), float(rng.normal()), next_obs, truncated=False, had_choice=True, decision=True)
        models.append(feeder.model)

    def one_by_one() -> None:
        for model in models:
            model.train(model.gradient_steps, model.batch_size)

    timings = {}
    for name, run in (("sequential_ms", one_by_one), ("batched_ms", lambda: train_together(models))):
        run()
        times = []
        for _ in range(rounds):
            started = time.perf_counter()
            run()
            times.append(time.perf_counter() - started)
        timings[name] = 1000.0 * float(np.median(times))
    return {**timings, "speedup": timings["sequential_ms"] / timings["batched_ms"]}
