"""From the gradients of many learners to their parameters: per-learner clipping, one optimizer step.

Each learner keeps its own optimizer (its state is saved in the learner's checkpoint). Stepping 16
small Adam optimizers one by one takes about twice as long here as one foreach call of torch's
functional ``adam`` over all their parameters and state tensors, so :func:`step_optimizers`
steps optimizers of equal settings that way (``sgd`` likewise).
"""

from __future__ import annotations

from typing import Sequence

import torch as th
from torch.optim import adam as adam_functional
from torch.optim import sgd as sgd_functional

CLIP_GUARD = 1e-6
"""``clip_grad_norm_`` scales by ``max_norm / (norm + 1e-6)``; the same guard keeps the same numbers."""


def clip_per_learner(grads: Sequence[th.Tensor], max_norms: th.Tensor) -> None:
    """Scale row g of every stacked gradient as ``clip_grad_norm_`` would at learner g's max norm.

    Parameters
    ----------
    grads:
        Gradients ``(G, ...)`` of the stacked parameters, changed in place.
    max_norms:
        ``(G,)`` maximal L2 norm of each learner's gradients; inf: not clipped.
    """
    finite = th.isfinite(max_norms)
    if not bool(finite.any()):
        return
    norms = th.stack([th.linalg.vector_norm(g.flatten(1), dim=1) for g in grads], dim=1)  # (G, tensors)
    # clip_grad_norm_ computes max_norm / (norm + guard) as a reciprocal times max_norm
    scale = th.clamp((th.linalg.vector_norm(norms, dim=1) + CLIP_GUARD).reciprocal() * max_norms, max=1.0)
    scale = th.where(finite, scale, th.ones_like(scale))
    for g in grads:
        g.mul_(scale.view(-1, *([1] * (g.dim() - 1))))


def _foreach_key(optimizer: th.optim.Optimizer) -> tuple | None:
    """Settings an optimizer must share with others to step in one foreach call; None: step alone."""
    if type(optimizer) not in (th.optim.Adam, th.optim.SGD) or len(optimizer.param_groups) != 1:
        return None
    group = optimizer.param_groups[0]
    params = group["params"]
    if any(p.grad is None or p.is_complex() for p in params):
        return None
    settings = tuple(sorted((k, v) for k, v in group.items() if k != "params"))
    if group.get("capturable") or group.get("differentiable") or group.get("fused"):
        return None
    try:
        hash(settings)  # a learning rate held in a tensor cannot be shared by a foreach call
    except TypeError:
        return None
    state = optimizer.state  # read with get: indexing its defaultdict would add empty entries
    if isinstance(optimizer, th.optim.Adam):
        ready = all("step" in state.get(p, {}) for p in params)  # the moments exist from the first step on
    else:
        ready = group["momentum"] == 0 or all(state.get(p, {}).get("momentum_buffer") is not None for p in params)
    return (type(optimizer), settings) if ready else None


def step_optimizers(optimizers: Sequence[th.optim.Optimizer]) -> None:
    """``step()`` each optimizer, from the gradients in its parameters' ``.grad``.

    Adam and SGD optimizers with equal settings (learning rate included) whose state exists
    (Adam's moments after its first step, SGD's momentum buffers) take one foreach call of torch's
    functional ``adam`` / ``sgd`` over all their parameters, which updates each optimizer's own
    state tensors in place; any other optimizer (or one before its first step) steps alone.

    Parameters
    ----------
    optimizers:
        The optimizers, e.g. the ``policy.optimizer`` of each learner.
    """
    together: dict[tuple, list[th.optim.Optimizer]] = {}
    for optimizer in optimizers:
        key = _foreach_key(optimizer)
        if key is None:
            optimizer.step()
        else:
            together.setdefault(key, []).append(optimizer)
    for (kind, _settings), members in together.items():
        group = members[0].param_groups[0]
        params = [p for opt in members for p in opt.param_groups[0]["params"]]
        states = [opt.state.get(p, {}) for opt in members for p in opt.param_groups[0]["params"]]  # SGD without momentum has none
        grads = [p.grad for p in params]
        with th.no_grad():
            if kind is th.optim.Adam:
                adam_functional.adam(
                    params, grads, [s["exp_avg"] for s in states], [s["exp_avg_sq"] for s in states],
                    [s["max_exp_avg_sq"] for s in states] if group["amsgrad"] else [], [s["step"] for s in states],
                    foreach=True, decoupled_weight_decay=group.get("decoupled_weight_decay", False), amsgrad=group["amsgrad"],
                    beta1=group["betas"][0], beta2=group["betas"][1], lr=group["lr"], weight_decay=group["weight_decay"],
                    eps=group["eps"], maximize=group["maximize"],
                )  # fmt: skip
            else:
                sgd_functional.sgd(
                    params, grads, [s.get("momentum_buffer") for s in states], foreach=True, weight_decay=group["weight_decay"],
                    momentum=group["momentum"], lr=group["lr"], dampening=group["dampening"], nesterov=group["nesterov"],
                    maximize=group["maximize"],
                )  # fmt: skip
