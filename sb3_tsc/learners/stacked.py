"""Q-networks stacked along a first axis: their forward pass and dropout masks.

Learners whose Q-networks have the same layers (on the grid: agents with as many neighbours) can
be evaluated together: the weights of each Linear layer are stacked into one ``(G, out, in)``
tensor and each layer is one batched matrix product (``baddbmm``). Networks that differ only in
their number of inputs or actions (lights with other numbers of lanes or phases) stack too, padded
with zeros (:func:`stack_key`): a zero input column adds nothing to the first layer's products,
and a padded action's zero row is never an action taken nor, masked, a best next action. The
Table 2 network is a chain of Linear, ReLU and Dropout layers
(:func:`~sb3_tsc.learners.batched.network_layers`), which is
all this evaluates. Dropout takes masks given by the caller, drawn by :func:`draw_dropout_masks`
exactly as torch's CPU dropout draws them, so a stacked fitting pass drops what each network's
own would have dropped.
"""

from __future__ import annotations

import weakref
from typing import Any, Sequence

import torch as th
import torch.nn.functional as F

from sb3_tsc.learners.batched import network_layers

Signature = tuple[tuple[Any, ...], ...]
"""Each layer of a Q-network: ``("linear", in, out)``, ``("relu",)`` or ``("dropout", p)``."""


LinearParameters = list[tuple[th.nn.Parameter, th.nn.Parameter]]
"""``(weight, bias)`` of each Linear layer of a network, in the order it applies them."""

# Walking a network's modules takes about 60 us, and a round needs it several times per learner;
# a network's layers are fixed once SB3 has built it (loading copies values into the same parameters).
_STRUCTURES: weakref.WeakKeyDictionary[th.nn.Module, tuple[Signature, LinearParameters]] = weakref.WeakKeyDictionary()


def network_structure(q_net: th.nn.Module) -> tuple[Signature, LinearParameters]:
    """What Q-networks stacked together must share (the kind and shape of each layer, dropout
    rates) and the network's Linear parameters; worked out once per network.

    Raises ``ValueError`` for a network :func:`~sb3_tsc.learners.batched.network_layers` refuses,
    a Linear layer without bias, or parameters outside its Linear layers.
    """
    known = _STRUCTURES.get(q_net)
    if known is not None:
        return known
    signature: list[tuple[Any, ...]] = []
    linears: LinearParameters = []
    for layer in network_layers(q_net):
        if isinstance(layer, th.nn.Linear):
            if layer.bias is None:
                raise ValueError("cannot stack a Linear layer without bias")
            signature.append(("linear", layer.in_features, layer.out_features))
            linears.append((layer.weight, layer.bias))
        elif isinstance(layer, th.nn.ReLU):
            signature.append(("relu",))
        else:
            signature.append(("dropout", float(layer.p)))
    if {id(p) for pair in linears for p in pair} != {id(p) for p in q_net.parameters()}:
        raise ValueError("the Q-network has parameters outside its Linear layers")
    _STRUCTURES[q_net] = (tuple(signature), linears)
    return _STRUCTURES[q_net]


def stack_key(signature: Signature) -> Signature:
    """What networks stacked together must share: their signature but the first layer's number of
    inputs and the last layer's number of outputs, which :func:`stack_parameters` pads."""
    linears = [k for k, layer in enumerate(signature) if layer[0] == "linear"]
    key = list(signature)
    key[linears[0]] = ("linear", None, key[linears[0]][2])
    key[linears[-1]] = ("linear", key[linears[-1]][1] if len(linears) > 1 else None, None)
    return tuple(key)


def _padded_to(t: th.Tensor, size: int | None, dim: int) -> th.Tensor:
    """``t`` with zeros appended along ``dim`` up to ``size`` (None or already that size: ``t``)."""
    missing = 0 if size is None else size - t.shape[dim]
    if not missing:
        return t
    return F.pad(t, [0, 0] * (t.dim() - 1 - dim % t.dim()) + [0, missing])  # F.pad lists the last axis first


def padded_stack(tensors: Sequence[th.Tensor], size: int | None = None) -> th.Tensor:
    """Tensors ``(..., w_g)`` stacked as ``(G, ..., size)``, zeros after each one's own ``w_g``."""
    return th.stack([_padded_to(t, size, -1) for t in tensors])


def stack_parameters(
    q_nets: Sequence[th.nn.Module], requires_grad: bool = False, inputs: int | None = None, outputs: int | None = None
) -> list[tuple[th.Tensor, th.Tensor]]:
    """Copies of the networks' Linear weights ``(G, out, in)`` and biases ``(G, out)``, stacked.

    Parameters
    ----------
    q_nets:
        G networks of one :func:`stack_key`.
    requires_grad:
        Make the stacks leaves of autograd (the fitting pass differentiates with respect to them).
    inputs, outputs:
        Pad the first layer's weights with zero columns to ``inputs`` and the last layer's
        weights and biases with zero rows to ``outputs``; None: the networks' own (all equal).
    """
    per_net = [network_structure(net)[1] for net in q_nets]
    last = len(per_net[0]) - 1
    stacked = []
    for k in range(last + 1):
        weights = [layers[k][0].detach() for layers in per_net]
        if k == 0:
            weights = [_padded_to(w, inputs, -1) for w in weights]
        if k == last:
            weights = [_padded_to(w, outputs, -2) for w in weights]
        biases = padded_stack([layers[k][1].detach() for layers in per_net], outputs if k == last else None)
        stacked.append((th.stack(weights).requires_grad_(requires_grad), biases.requires_grad_(requires_grad)))
    return stacked


def stacked_forward(
    signature: Signature, parameters: Sequence[tuple[th.Tensor, th.Tensor]], x: th.Tensor, masks: Sequence[th.Tensor] | None = None
) -> th.Tensor:
    """Q-values of G stacked networks: ``x`` of shape ``(G, batch, inputs)`` to ``(G, batch, actions)``.

    Parameters
    ----------
    signature:
        The networks' signature (:func:`network_structure`).
    parameters:
        Stacked ``(weight, bias)`` per Linear layer (:func:`stack_parameters`).
    x:
        Flat observations.
    masks:
        Scaled dropout masks ``(G, batch, features)``, one per dropout layer of rate > 0 in order
        (the fitting pass); None: dropout off.
    """
    linear = iter(parameters)
    dropped = iter(masks or ())
    for layer in signature:
        if layer[0] == "linear":
            weight, bias = next(linear)
            x = th.baddbmm(bias.unsqueeze(1), x, weight.transpose(1, 2))
        elif layer[0] == "relu":
            x = th.relu(x)
        elif masks is not None and layer[1] > 0:  # rate 0: torch's dropout returns its input untouched
            x = x * next(dropped)
    return x


def dropout_widths(signature: Signature) -> list[tuple[int, float]]:
    """``(features, rate)`` at each dropout layer of rate > 0, in the order the network applies them."""
    width = next(layer[1] for layer in signature if layer[0] == "linear")
    widths = []
    for layer in signature:
        if layer[0] == "linear":
            width = layer[2]
        elif layer[0] == "dropout" and layer[1] > 0:
            widths.append((width, layer[1]))
    return widths


def draw_dropout_masks(widths: Sequence[tuple[int, float]], batch_size: int) -> list[th.Tensor]:
    """The scaled masks of one fitting pass, drawn from torch's global generator.

    CPU dropout (``at::dropout`` on a CPU tensor) draws ``empty_like(x).bernoulli_(1 - p)`` and
    divides it by ``1 - p``; the same calls on tensors of the same shape, in the same order, take
    the same numbers from the generator and leave it in the same state.

    Parameters
    ----------
    widths:
        :func:`dropout_widths` of the network.
    batch_size:
        Rows of the batch.
    """
    return [th.empty(batch_size, width, dtype=th.float32).bernoulli_(1.0 - rate).div_(1.0 - rate) for width, rate in widths]
