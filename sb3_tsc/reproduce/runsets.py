"""The experiments of thesis section 5.6 as declared sets of runs.

``experiments/configs/reproduce.toml`` declares each experiment (which schemes, weights, configs,
max greens, seeds) and the scales; :func:`plan_runs` expands them into :class:`RunSpec` items with
a folder each under the results root. Trained models are shared: testing, sensitivity and t-SNE
evaluate the runs of ``training/`` (and ``weights/`` trains its own S2R2L per weight).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.sim2real import sim2real_runs
from sb3_tsc.reproduce.specs import RunSpec, Scale
from sb3_tsc.scenario import TEST_SCHEDULE

EXPERIMENTS = ("calibration", "weights", "training", "testing", "sensitivity", "tsne", "fullscale", "networks", "sim2real")
KINDS = ("train", "evaluate", "controller", "network", "fine-tune")


def load_plan(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"experiment plan '{path}' does not exist")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"experiment plan '{path}' is not valid TOML ({exc})") from None


def scale_from_plan(plan: dict[str, Any], name: str) -> Scale:
    scales = plan.get("scales", {})
    if name not in scales:
        raise ConfigError(f"unknown scale '{name}'; choose one of {', '.join(scales)}")
    s = scales[name]
    return Scale(name, float(s["train_episode_s"]), int(s["train_episodes"]), float(s["eval_episode_s"]), tuple(int(x) for x in s["seeds"]))


def _seeds(section: dict[str, Any], scale: Scale) -> tuple[int, ...]:
    choice = section.get("seeds", "all")
    if choice == "first":
        return scale.seeds[:1]
    if choice == "all":
        return scale.seeds
    raise ConfigError(f"seeds must be 'first' or 'all', not {choice!r}")


SCENARIO_FILES = ("net", "routes", "sumocfg")


def demand_reading(plan: dict[str, Any]) -> dict[str, Any]:
    """What every run of the plan simulates (``[scenario]``): the grid's schedules read as it says
    (default: the calibrated reading), or your own files (``net``/``routes`` or ``sumocfg``, under
    ``"files"``), which every run then trains and tests on.

    It is part of every run's parameters, so a run made on another scenario is never taken for a
    finished one.
    """
    section = plan.get("scenario", {})
    files = {k: section[k] for k in SCENARIO_FILES if section.get(k)}
    if files:
        return {"files": {k: (list(v) if k == "routes" else str(v)) for k, v in files.items()}}
    return {"reading": section.get("reading", TEST_SCHEDULE.reading), "demand_scale": float(section.get("demand_scale", TEST_SCHEDULE.scale))}


def _train(config: str, scheme: str, seed: int, scale: Scale, key: str, demand: dict[str, Any], self_weight: float | None = None) -> RunSpec:
    params = {
        "config": config,
        "scheme": scheme,
        "seed": seed,
        "episodes": scale.train_episodes,
        "episode_s": scale.train_episode_s,
        **demand,
    }
    if self_weight is not None:
        params["self_weight"] = self_weight
    return RunSpec(key, "train", params)


def _evaluate(key: str, checkpoint: str, scale: Scale, seed: int, demand: dict[str, Any], **extra: Any) -> RunSpec:
    return RunSpec(key, "evaluate", {"checkpoint": checkpoint, "seconds": scale.eval_episode_s, "seed": seed, **demand, **extra}, (checkpoint,))


def _controller(key: str, name: str, scale: Scale, seed: int, demand: dict[str, Any], **extra: Any) -> RunSpec:
    return RunSpec(key, "controller", {"controller": name, "seconds": scale.eval_episode_s, "seed": seed, **demand, **extra})


def calibration_key(reading: str, factor: float, seed: int) -> str:
    return f"calibration/{reading}/x{factor:g}/seed{seed}"


def calibration_episode_s(scale: Scale, plan: dict[str, Any]) -> float:
    """Episode length of the calibration runs at ``scale`` (the plan names one per scale)."""
    return float(plan.get("calibration", {}).get("episode_s", {}).get(scale.name, scale.eval_episode_s))


def calibration_runs(scale: Scale, plan: dict[str, Any]) -> list[RunSpec]:
    """Max Pressure on the test schedule for every reading and scale of ``plan['calibration']``."""
    section = plan.get("calibration", {})
    seconds = calibration_episode_s(scale, plan)
    runs = []
    for reading, factors in section.get("readings", {}).items():
        for factor in factors:
            for seed in _seeds(section, scale):
                params = {"controller": "max-pressure", "seconds": seconds, "seed": seed, "demand": "test", "reading": reading, "demand_scale": float(factor)}
                runs.append(RunSpec(calibration_key(reading, float(factor), seed), "controller", params))
    return runs


NETWORK_FILES = ("net.net.xml", "trips.rou.xml")


def network_runs(scale: Scale, plan: dict[str, Any]) -> list[RunSpec]:
    """For every network of ``plan['networks']`` and seed: its inputs, then every controller on them."""
    sec = plan.get("networks", {})
    seconds = float(sec.get("seconds", 3600.0))
    runs = []
    for name, net in sec.get("nets", {}).items():
        for seed in _seeds(sec, scale):
            inputs = f"networks/{name}/inputs/seed{seed}"
            runs.append(RunSpec(inputs, "network", {"netgenerate": list(net["netgenerate"]), "trip_period_s": float(net["trip_period_s"]), "seconds": seconds, "seed": seed}))
            files = {"net": f"{inputs}/{NETWORK_FILES[0]}", "routes": f"{inputs}/{NETWORK_FILES[1]}"}
            for controller in sec.get("controllers", []):
                runs.append(RunSpec(f"networks/{name}/{controller}/seed{seed}", "controller", {"controller": controller, "seconds": seconds, "seed": seed, **files}, (inputs,)))
    return runs


def validation_seed(seed: int) -> int:
    """The seed of the validation episodes of a training run with ``seed``."""
    from sb3_tsc.runner.config import TrainConfig

    return TrainConfig(seed=seed).validation_seed


def training_key(config: str, scheme: str, seed: int) -> str:
    return f"training/{config}/{scheme}/seed{seed}"


def experiment_runs(name: str, scale: Scale, plan: dict[str, Any]) -> list[RunSpec]:
    """The runs of one experiment, including the trainings its evaluations need."""
    if name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment '{name}'; choose one of {', '.join(EXPERIMENTS)} or all")
    sec = plan.get(name, {})
    runs: list[RunSpec] = []
    seeds = _seeds(sec, scale)
    demand = demand_reading(plan)
    if name == "calibration":
        runs += calibration_runs(scale, plan)
    elif name == "networks":
        runs += network_runs(scale, plan)
    elif name == "sim2real":
        runs += sim2real_runs(scale, plan, seeds, demand)
    elif name == "weights":
        for config in sec["configs"]:
            for seed in seeds:
                for n in sec["self_weights"]:
                    base = f"weights/{config}/n{n:g}/seed{seed}"
                    runs.append(_train(config, "s2r2l", seed, scale, f"{base}/train", demand, self_weight=float(n)))
                    runs.append(_evaluate(f"{base}/test", f"{base}/train", scale, seed, demand))
        for controller in sec.get("controllers", []):
            for seed in seeds:  # the test episodes of the scheme comparison, shared with it
                runs.append(_controller(f"testing/controllers/{controller}/seed{seed}", controller, scale, seed, demand))
    elif name == "training":
        for config in sec["configs"]:
            for scheme in sec["schemes"]:
                for seed in seeds:
                    runs.append(_train(config, scheme, seed, scale, training_key(config, scheme, seed), demand))
        for controller in sec.get("controllers", []):
            for seed in seeds:  # the validation episodes of the trainings of this seed
                params = {"controller": controller, "seconds": scale.train_episode_s, "seed": validation_seed(seed), "demand": "train", **demand}
                runs.append(RunSpec(f"training/controllers/{controller}/seed{seed}", "controller", params))
    elif name in ("testing", "fullscale"):  # fullscale: the testing runs of a smaller selection, for the paper scale
        for config in sec["configs"]:
            for scheme in sec["schemes"]:
                for seed in seeds:
                    runs.append(_train(config, scheme, seed, scale, training_key(config, scheme, seed), demand))
                    runs.append(_evaluate(f"testing/{config}/{scheme}/seed{seed}", training_key(config, scheme, seed), scale, seed, demand))
        for controller in sec["controllers"]:
            for seed in seeds:
                runs.append(_controller(f"testing/controllers/{controller}/seed{seed}", controller, scale, seed, demand))
    elif name == "sensitivity":
        for config in sec["configs"]:
            for seed in seeds:
                trained = training_key(config, "s2r2l", seed)
                runs.append(_train(config, "s2r2l", seed, scale, trained, demand))
                for g in sec["max_green_s"]:
                    runs.append(_evaluate(f"sensitivity/{config}/s2r2l/seed{seed}/max_green_{g:g}", trained, scale, seed, demand, max_green_s=float(g)))
        for controller in sec["controllers"]:
            for seed in seeds:
                for g in sec["max_green_s"]:
                    runs.append(_controller(f"sensitivity/controllers/{controller}/seed{seed}/max_green_{g:g}", controller, scale, seed, demand, max_green_s=float(g)))
    elif name == "tsne":
        for config in sec["configs"]:
            for seed in seeds:
                trained = training_key(config, "s2r2l", seed)
                runs.append(_train(config, "s2r2l", seed, scale, trained, demand))
                runs.append(_evaluate(f"tsne/{config}/s2r2l/seed{seed}", trained, scale, seed, demand, record_activations=True))
    return runs


# "all" runs the scheme comparison first, so that an interrupted sweep has its main results
ALL_ORDER = ("calibration", "testing", "training", "sensitivity", "tsne", "weights", "networks")


def plan_runs(names: list[str], scale: Scale, plan: dict[str, Any]) -> list[RunSpec]:
    """Runs of several experiments, each key once, in execution order.

    Rule-based controllers come first (cheap, need nothing); every evaluation follows the
    training it needs, so results complete one by one rather than all at the end.
    """
    if "all" in names:
        names = list(ALL_ORDER)
    seen: dict[str, RunSpec] = {}
    for name in names:
        for run in experiment_runs(name, scale, plan):
            seen.setdefault(run.key, run)
    runs = list(seen.values())
    order = {"network": 0, "controller": 1}  # inputs, then the cheap rule-based runs, then the rest
    return sorted(runs, key=lambda r: order.get(r.kind, 2))
