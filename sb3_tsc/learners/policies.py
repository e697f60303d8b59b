"""The Q-network of thesis Table 2: input -> 64 ReLU -> dropout -> 32 ReLU -> one Q per stage.

SB3's ``net_arch`` cannot put dropout after the first layer only, so the first layer and its
dropout are a features extractor and ``net_arch=[32]`` builds the rest. Dropout is active only
while the network is in training mode, which SB3 sets for the fitting pass alone (acting goes
through ``predict``, which switches it off, and the target network is never in training mode).
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor


class DropoutMlpExtractor(BaseFeaturesExtractor):
    """``Linear(n_in, features_dim) -> ReLU -> Dropout(dropout)``.

    Parameters
    ----------
    observation_space:
        Flat Box observation space.
    features_dim:
        Width of the first layer (thesis: 64).
    dropout:
        Dropout probability after it (thesis: 0.4).
    """

    def __init__(self, observation_space: spaces.Box, features_dim: int = 64, dropout: float = 0.4) -> None:
        super().__init__(observation_space, features_dim)
        n_in = int(spaces.flatdim(observation_space))
        self.net = th.nn.Sequential(
            th.nn.Flatten(),
            th.nn.Linear(n_in, features_dim),
            th.nn.ReLU(),
            th.nn.Dropout(p=dropout),
        )

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.net(observations)


def thesis_policy_kwargs(
    first_layer: int = 64,
    hidden: tuple[int, ...] = (32,),
    dropout: float = 0.4,
    optimizer: str = "sgd",
    optimizer_kwargs: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """``policy_kwargs`` for SB3's ``DQN`` building the Table 2 network.

    Parameters
    ----------
    first_layer:
        Width of the layer followed by dropout.
    hidden:
        Widths of the remaining hidden layers.
    dropout:
        Dropout probability after the first layer.
    optimizer:
        ``"sgd"`` (thesis) or ``"adam"``.
    optimizer_kwargs:
        Extra optimizer arguments (e.g. momentum).
    """
    optimizers = {"sgd": th.optim.SGD, "adam": th.optim.Adam}
    if optimizer not in optimizers:
        from sb3_tsc.errors import ConfigError

        raise ConfigError(f"unknown optimizer '{optimizer}'; choose one of {', '.join(optimizers)}")
    return {
        "features_extractor_class": DropoutMlpExtractor,
        "features_extractor_kwargs": {"features_dim": first_layer, "dropout": dropout},
        "net_arch": list(hidden),
        "activation_fn": th.nn.ReLU,
        "optimizer_class": optimizers[optimizer],
        "optimizer_kwargs": dict(optimizer_kwargs or {}),
    }
