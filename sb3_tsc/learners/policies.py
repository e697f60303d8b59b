"""The Q-network of thesis Table 2: input -> 64 ReLU -> 32 ReLU -> one Q per stage, with dropout.

Table 2 lists dropout (p = 0.4) on the linkages from layer 1 (the input features) to layer 2, and
the text puts it "between the first and second layers": ``dropout_at="input"`` drops input
features before the first fully connected layer. ``dropout_at="hidden"`` drops the 64 units of the
first hidden layer instead (this project's first reading, kept for the tuned configuration and
for learners saved with it).

SB3's ``net_arch`` cannot put dropout at one layer only, so the first layer and its dropout are a
features extractor and ``net_arch=[32]`` builds the rest. Dropout is active only while the network
is in training mode, which the learner sets for the fitting pass alone (acting goes through
``predict`` or ``q_values``, which switch it off, and the target network is never in training mode).
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

DROPOUT_PLACES = ("input", "hidden")


class DropoutMlpExtractor(BaseFeaturesExtractor):
    """``Dropout -> Linear(n_in, features_dim) -> ReLU`` (input) or ``Linear -> ReLU -> Dropout`` (hidden).

    Parameters
    ----------
    observation_space:
        Flat Box observation space.
    features_dim:
        Width of the first layer (thesis: 64).
    dropout:
        Dropout probability (thesis: 0.4).
    dropout_at:
        ``input`` (thesis Table 2) or ``hidden`` (after the first layer).
    """

    def __init__(self, observation_space: spaces.Box, features_dim: int = 64, dropout: float = 0.4, dropout_at: str = "hidden") -> None:
        super().__init__(observation_space, features_dim)
        if dropout_at not in DROPOUT_PLACES:
            raise ValueError(f"dropout_at must be one of {DROPOUT_PLACES}, not {dropout_at!r}")
        n_in = int(spaces.flatdim(observation_space))
        layers: list[th.nn.Module] = [th.nn.Flatten(), th.nn.Linear(n_in, features_dim), th.nn.ReLU(), th.nn.Dropout(p=dropout)]
        if dropout_at == "input":
            layers = [th.nn.Flatten(), th.nn.Dropout(p=dropout), th.nn.Linear(n_in, features_dim), th.nn.ReLU()]
        self.net = th.nn.Sequential(*layers)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.net(observations)


def thesis_policy_kwargs(
    first_layer: int = 64,
    hidden: tuple[int, ...] = (32,),
    dropout: float = 0.4,
    optimizer: str = "sgd",
    optimizer_kwargs: dict[str, Any] | None = None,
    dropout_at: str = "input",
) -> dict[str, Any]:
    """``policy_kwargs`` for SB3's ``DQN`` building the Table 2 network.

    Parameters
    ----------
    first_layer:
        Width of the first hidden layer.
    hidden:
        Widths of the remaining hidden layers.
    dropout:
        Dropout probability after the first layer.
    optimizer:
        ``"sgd"`` (thesis) or ``"adam"``.
    optimizer_kwargs:
        Extra optimizer arguments (e.g. momentum).
    dropout_at:
        ``input`` (thesis Table 2) or ``hidden``.
    """
    optimizers = {"sgd": th.optim.SGD, "adam": th.optim.Adam}
    if optimizer not in optimizers:
        from sb3_tsc.errors import ConfigError

        raise ConfigError(f"unknown optimizer '{optimizer}'; choose one of {', '.join(optimizers)}")
    return {
        "features_extractor_class": DropoutMlpExtractor,
        "features_extractor_kwargs": {"features_dim": first_layer, "dropout": dropout, "dropout_at": dropout_at},
        "net_arch": list(hidden),
        "activation_fn": th.nn.ReLU,
        "optimizer_class": optimizers[optimizer],
        "optimizer_kwargs": dict(optimizer_kwargs or {}),
    }
