"""Greedy actions of many learners at once: one batched matrix product per layer and group.

Acting one agent at a time costs a few tens of microseconds of torch overhead per agent and
control step, comparable to a fifth of SUMO's step on the grid when 16 agents act. Learners whose
Q-networks have the same layer shapes (on the grid: every agent with the same number of
neighbours) are stacked into one group, and a group's Q-values are computed with one ``einsum``
per layer in numpy. With dropout off (acting, evaluation) the Table 2 network is a plain chain of
``Linear`` and ``ReLU``, which is all this evaluates; a network with any other layer is refused.

The stacked weights are a snapshot: :meth:`BatchedGreedy.sync` takes a new one when a learner
has learned since (evaluation never changes them). :meth:`BatchedGreedy.epsilon_greedy` applies
:func:`~sb3_tsc.learners.acting.epsilon_greedy` to each learner in turn, so batching changes the
speed, not the random stream.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th

from sb3_tsc.learners.acting import epsilon_greedy

_SKIPPED = (th.nn.Flatten, th.nn.Identity)  # no-ops on a batch of flat observations
_LAYERS = (th.nn.Linear, th.nn.ReLU, th.nn.Dropout)


def network_layers(q_net: th.nn.Module) -> list[th.nn.Module]:
    """The ``Linear``, ``ReLU`` and ``Dropout`` layers of a Q-network, in the order it applies them.

    Raises ``ValueError`` when the network holds any other layer than these, Flatten or Identity.
    """
    layers: list[th.nn.Module] = []
    for module in q_net.modules():
        if isinstance(module, _LAYERS):
            layers.append(module)
        elif len(list(module.children())) == 0 and not isinstance(module, _SKIPPED):
            raise ValueError(f"cannot batch a Q-network holding {type(module).__name__}")
    if not any(isinstance(m, th.nn.Linear) for m in layers):
        raise ValueError("the Q-network has no Linear layer")
    return layers


def linear_chain(q_net: th.nn.Module) -> list[tuple[np.ndarray, np.ndarray, bool]]:
    """``(weight, bias, relu_after)`` of every ``Linear`` of a Q-network, in order (dropout off).

    Raises ``ValueError`` as :func:`network_layers` does, and for a ReLU before the first Linear.
    """
    layers: list[tuple[np.ndarray, np.ndarray, bool]] = []
    for module in network_layers(q_net):
        if isinstance(module, th.nn.Linear):
            bias = module.bias.detach().cpu().numpy() if module.bias is not None else np.zeros(module.out_features, np.float32)
            layers.append((module.weight.detach().cpu().numpy().copy(), bias.copy(), False))
        elif isinstance(module, th.nn.ReLU):
            if not layers:
                raise ValueError("a ReLU before the first Linear layer is not supported")
            w, b, _ = layers[-1]
            layers[-1] = (w, b, True)
    return layers


class BatchedGreedy:
    """Greedy stage requests of a set of learners, computed group by group.

    Parameters
    ----------
    learners:
        Agent -> learner (anything with a ``q_net``), e.g. :class:`PrioritizedDQN`.
    """

    def __init__(self, learners: dict[str, Any]) -> None:
        self.learners = dict(learners)
        self.refresh()

    def _versions(self) -> tuple:
        return tuple(getattr(m, "learning_steps", 0) for m in self.learners.values())

    def sync(self) -> None:
        """Take a new snapshot if any learner has learned since the last one."""
        if self._versions() != self._snapshot_of:
            self.refresh()

    def refresh(self) -> None:
        """Take a new snapshot of every learner's weights."""
        self._snapshot_of = self._versions()
        chains = {a: linear_chain(m.q_net) for a, m in self.learners.items()}
        groups: dict[tuple, list[str]] = {}
        for agent, chain in chains.items():
            signature = tuple((w.shape, relu) for w, _b, relu in chain)
            groups.setdefault(signature, []).append(agent)
        self.groups: list[tuple[list[str], list[tuple[np.ndarray, np.ndarray, bool]]]] = []
        for agents in groups.values():
            stacked = []
            for layer in range(len(chains[agents[0]])):
                w = np.stack([chains[a][layer][0] for a in agents])  # (G, out, in)
                b = np.stack([chains[a][layer][1] for a in agents])  # (G, out)
                stacked.append((w, b, chains[agents[0]][layer][2]))
            self.groups.append((agents, stacked))

    def q_values(self, observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Q-values of every agent's observation (float32, as the learners compute them)."""
        out: dict[str, np.ndarray] = {}
        for agents, layers in self.groups:
            x = np.stack([np.asarray(observations[a], dtype=np.float32).ravel() for a in agents])
            for w, b, relu in layers:
                x = np.einsum("goi,gi->go", w, x) + b
                if relu:
                    np.maximum(x, 0.0, out=x)
            out.update(zip(agents, x))
        return out

    def act(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        """Greedy action of every agent (the first of equal Q-values, as ``argmax`` picks)."""
        return {a: int(q.argmax()) for a, q in self.q_values(observations).items()}

    def epsilon_greedy(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        """Each learner's epsilon-greedy action, with its own ``exploration_rate`` (see module doc)."""
        self.sync()
        best = self.act(observations)
        return {
            agent: int(epsilon_greedy(np.array([best[agent]]), learner.exploration_rate, learner.action_space)[0])
            for agent, learner in self.learners.items()
        }
