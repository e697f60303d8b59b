"""Running episodes: building env stacks, training in lockstep or shared, and evaluation.

Names are loaded on first use, so that the command line can read the run configurations
(:mod:`sb3_tsc.runner.config`) without importing torch and Stable-Baselines3.
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "EvalConfig": "config",
    "ScenarioConfig": "config",
    "TrainConfig": "config",
    "load_config": "config",
    "EnvFactory": "envs",
    "make_env": "envs",
    "checkpoint_config": "evaluation",
    "evaluate": "evaluation",
    "prepare_out_dir": "evaluation",
    "run_episode": "evaluation",
    "train": "training",
}
__all__ = list(_WHERE)


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
