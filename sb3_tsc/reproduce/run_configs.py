"""The typed configuration of a run of the plan, from its declared parameters."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.env import EnvConfig
from sb3_tsc.reproduce.resco import resco_run_config
from sb3_tsc.reproduce.specs import RunSpec
from sb3_tsc.runner import EvalConfig, ScenarioConfig, TrainConfig, checkpoint_config, load_config


def run_config(run: RunSpec, root: Path, configs_dir: Path) -> TrainConfig | EvalConfig:
    """The typed configuration of a run of the plan (the runs' own ``params`` stay as declared)."""
    p = run.params
    if "map" in p:  # a benchmark map under its protocol (reproduce resco)
        return resco_run_config(run, root, configs_dir)
    if run.kind == "train":
        config = load_config(Path(configs_dir) / f"{p['config']}.toml").with_overrides(
            scheme=p["scheme"], seed=p["seed"], episodes=p["episodes"], self_weight=p.get("self_weight"), env={"episode_s": p["episode_s"]}
        ).with_overrides(**p.get("overrides", {}))
        return replace(config, scenario=run_scenario(p, config.train_demand, config.rows, config.cols))
    env: dict[str, Any] = {"episode_s": p["seconds"], "seed": p["seed"]}
    if "max_green_s" in p:
        env["timing"] = {"max_green_s": p["max_green_s"]}
    if "net" in p:  # a network of the run set's own (kind "network")
        scenario = ScenarioConfig(net=str(root / p["net"]), routes=(str(root / p["routes"]),))
    else:
        scenario = run_scenario(p, p.get("demand", "test"))
    if run.kind == "evaluate":
        return checkpoint_config(root / p["checkpoint"], scenario=scenario, env=env, record_activations=p.get("record_activations", False))
    if run.kind == "controller":
        return EvalConfig(env=EnvConfig.from_dict(env), scenario=scenario, controller=p["controller"])
    raise ValueError(f"unknown run kind {run.kind!r}")


def run_scenario(params: dict[str, Any], demand: str, rows: int = 4, cols: int = 4) -> ScenarioConfig:
    """The run's own files, or the built-in grid with ``demand``, read as the run's parameters say."""
    files = params.get("files")
    if files:
        return ScenarioConfig(
            net=files.get("net"), routes=tuple(files.get("routes", ())), sumocfg=files.get("sumocfg"),
            reality=params.get("reality"), randomise=params.get("randomise"),
        )  # fmt: skip
    return ScenarioConfig(
        rows=rows, cols=cols, demand=demand, reading=params.get("reading"), demand_scale=params.get("demand_scale"),
        reality=params.get("reality"), randomise=params.get("randomise"),
    )  # fmt: skip
