"""The benchmark's run settings: the side-by-side timing rules, a network's scenario and env
config, and the thesis training configuration."""

from __future__ import annotations

from pathlib import Path
from typing import Any

CONFIGS = Path(__file__).resolve().parents[2] / "experiments" / "configs"

# the side-by-side timing rules: 5 s decisions, 3 s yellow, 10/60 s min/max green, no warm-up
SIDE_BY_SIDE = {"timing": {"control_step_s": 5.0, "yellow_s": 3.0, "all_red_s": 0.0, "min_green_s": 10.0, "max_green_s": 60.0}, "warmup_s": 0.0, "clearance_from_program": False}


def scenario_of(network: dict[str, Any]):
    """The scenario of one of the benchmark's networks (``{"net", "routes", "sumo_args"}``)."""
    from sb3_tsc.runner import ScenarioConfig

    return ScenarioConfig(net=network["net"], routes=(network["routes"],))


def env_config(network: dict[str, Any], seconds: float, seed: int):
    """The env config of a side-by-side run on ``network``."""
    from sb3_tsc.env import EnvConfig

    return EnvConfig.from_dict({**SIDE_BY_SIDE, "episode_s": seconds, "seed": seed, "sumo_args": network["sumo_args"]})


def thesis_config(seconds: float, seed: int, network: dict[str, Any] | None = None):
    """One episode of S2R2L training with the thesis configuration (on ``network``'s SUMO options, if given)."""
    from sb3_tsc.runner.config import load_config

    env = {"episode_s": seconds} if network is None else {"episode_s": seconds, "sumo_args": network["sumo_args"]}
    return load_config(CONFIGS / "thesis.toml").with_overrides(scheme="s2r2l", episodes=1, seed=seed, env=env)
