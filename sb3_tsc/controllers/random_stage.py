"""Uniformly random stage requests: a floor for any learned controller."""

from __future__ import annotations

from typing import Any

import numpy as np


class RandomStage:
    """Requests a uniformly random stage every control step.

    Parameters
    ----------
    seed:
        Seed of the controller's own generator.
    """

    def __init__(self, seed: int = 0) -> None:
        self.seed = seed
        self.rng = np.random.default_rng(seed)

    def reset(self, env: Any) -> None:
        return None

    def act(self, env: Any) -> dict[str, int]:
        return {a: int(self.rng.integers(t.n_stages)) for a, t in env.timers.items()}
