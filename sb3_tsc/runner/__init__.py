"""Running episodes: building env stacks, training in lockstep or shared, and evaluation.

Names are loaded on first use, so that the command line can read the run configurations
(:mod:`sb3_tsc.runner.config`) without importing torch and Stable-Baselines3.
"""

from __future__ import annotations

from sb3_tsc.lazy import lazy_attributes

_WHERE = {
    "EvalConfig": "eval_config",
    "ScenarioConfig": "config",
    "TrainConfig": "config",
    "load_config": "config",
    "EnvFactory": "envs",
    "make_env": "envs",
    "checkpoint_config": "evaluation",
    "evaluate": "evaluation",
    "run_folder": "folders",
    "run_episode": "evaluation",
    "train": "training",
}
__all__ = list(_WHERE)


__getattr__ = lazy_attributes(__name__, _WHERE)
