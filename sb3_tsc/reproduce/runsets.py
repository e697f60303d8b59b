"""The experiments of thesis section 5.6 as declared sets of runs.

``experiments/configs/reproduce.toml`` declares each experiment (which schemes, weights, configs,
max greens, seeds) and the scales; :func:`plan_runs` expands them into :class:`RunSpec` items with
a folder each under the results root. Trained models are shared: testing, sensitivity and t-SNE
evaluate the runs of ``training/`` (and ``weights/`` trains its own S2R2L per weight).

Seeds: a training's folder is named by its training seed, a test episode's by its SUMO test
seed. The k-th training seed of a scale is tested on its k-th test seed, and every controller
of a section runs those same test episodes, so rows pair by test seed. Validation episodes stay
on each training's own validation seed (train demand); no test seed is used for any choice.
"""

from __future__ import annotations

from typing import Any

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.plan import Plan, load_plan, scale_from_plan
from sb3_tsc.reproduce.resco import resco_runs
from sb3_tsc.reproduce.resco_plan import TEST_SEEDS
from sb3_tsc.reproduce.resco_search import resco_search_runs
from sb3_tsc.reproduce.sections import SchemesPlan, SensitivityPlan, TrainingPlan, TsnePlan, WeightsPlan
from sb3_tsc.reproduce.sim2real import sim2real_runs
from sb3_tsc.reproduce.specs import RunSpec, Scale, validation_seed

__all__ = ["EXPERIMENTS", "KINDS", "Plan", "RunSpec", "Scale", "experiment_runs", "load_plan", "plan_runs", "scale_from_plan"]

EXPERIMENTS = ("calibration", "weights", "training", "testing", "sensitivity", "tsne", "fullscale", "networks", "sim2real", "resco", "resco-search")
KINDS = ("train", "evaluate", "controller", "network", "fine-tune")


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


def calibration_episode_s(scale: Scale, plan: Plan) -> float:
    """Episode length of the calibration runs at ``scale`` (the plan names one per scale)."""
    return plan.calibration.episode_s_at(scale) if plan.calibration is not None else scale.eval_episode_s


def calibration_runs(scale: Scale, plan: Plan) -> list[RunSpec]:
    """Max Pressure on the train schedule, on the validation seeds of ``[calibration]``, for every
    reading and scale it names (the test demand is never used to choose)."""
    sec = plan.section("calibration")
    seconds = sec.episode_s_at(scale)
    runs = []
    for reading, factors in sec.readings.items():
        for factor in factors:
            for seed in sec.seeds:
                params = {"controller": "max-pressure", "seconds": seconds, "seed": seed, "demand": "train", "reading": reading, "demand_scale": factor}
                runs.append(RunSpec(calibration_key(reading, factor, seed), "controller", params))
    return runs


NETWORK_FILES = ("net.net.xml", "trips.rou.xml")


def network_runs(scale: Scale, plan: Plan) -> list[RunSpec]:
    """For every network of ``[networks]`` and seed: its inputs, then every controller on them."""
    sec = plan.section("networks")
    runs = []
    for name, net in sec.nets.items():
        for seed in sec.seeds_of(scale):
            inputs = f"networks/{name}/inputs/seed{seed}"
            runs.append(RunSpec(inputs, "network", {"netgenerate": list(net.netgenerate), "trip_period_s": net.trip_period_s, "seconds": sec.seconds, "seed": seed}))
            files = {"net": f"{inputs}/{NETWORK_FILES[0]}", "routes": f"{inputs}/{NETWORK_FILES[1]}"}
            for controller in sec.controllers:
                runs.append(RunSpec(f"networks/{name}/{controller}/seed{seed}", "controller", {"controller": controller, "seconds": sec.seconds, "seed": seed, **files}, (inputs,)))
    return runs


def training_key(config: str, scheme: str, seed: int) -> str:
    return f"training/{config}/{scheme}/seed{seed}"


def controller_test_key(controller: str, test_seed: int) -> str:
    return f"testing/controllers/{controller}/seed{test_seed}"


def _weights(sec: WeightsPlan, scale: Scale, demand: dict[str, Any]) -> list[RunSpec]:
    runs = []
    for config in sec.configs:
        for seed, test_seed in sec.pairs_of(scale):
            for n in sec.self_weights:
                trained = f"weights/{config}/n{n:g}/seed{seed}/train"
                runs.append(_train(config, "s2r2l", seed, scale, trained, demand, self_weight=n))
                runs.append(_evaluate(f"weights/{config}/n{n:g}/seed{test_seed}/test", trained, scale, test_seed, demand))
    for controller in sec.controllers:
        for test_seed in sec.test_seeds_of(scale):  # the test episodes of the scheme comparison, shared with it
            runs.append(_controller(controller_test_key(controller, test_seed), controller, scale, test_seed, demand))
    return runs


def _training(sec: TrainingPlan, scale: Scale, demand: dict[str, Any]) -> list[RunSpec]:
    runs = [
        _train(config, scheme, seed, scale, training_key(config, scheme, seed), demand)
        for config in sec.configs
        for scheme in sec.schemes
        for seed in sec.seeds_of(scale)
    ]
    for controller in sec.controllers:
        for seed in sec.seeds_of(scale):  # the validation episodes of the trainings of this seed
            params = {"controller": controller, "seconds": scale.train_episode_s, "seed": validation_seed(seed), "demand": "train", **demand}
            runs.append(RunSpec(f"training/controllers/{controller}/seed{seed}", "controller", params))
    return runs


def _testing(sec: SchemesPlan, scale: Scale, demand: dict[str, Any]) -> list[RunSpec]:
    """The testing runs (``[testing]``, or the smaller selection of ``[fullscale]`` for the paper scale)."""
    runs = []
    for config in sec.configs:
        for scheme in sec.schemes:
            for seed, test_seed in sec.pairs_of(scale):
                runs.append(_train(config, scheme, seed, scale, training_key(config, scheme, seed), demand))
                runs.append(_evaluate(f"testing/{config}/{scheme}/seed{test_seed}", training_key(config, scheme, seed), scale, test_seed, demand))
    for controller in sec.controllers:
        for test_seed in sec.test_seeds_of(scale):
            runs.append(_controller(controller_test_key(controller, test_seed), controller, scale, test_seed, demand))
    return runs


def _sensitivity(sec: SensitivityPlan, scale: Scale, demand: dict[str, Any]) -> list[RunSpec]:
    runs = []
    for config in sec.configs:
        for seed, test_seed in sec.pairs_of(scale):
            trained = training_key(config, "s2r2l", seed)
            runs.append(_train(config, "s2r2l", seed, scale, trained, demand))
            for g in sec.max_green_s:
                runs.append(_evaluate(f"sensitivity/{config}/s2r2l/seed{test_seed}/max_green_{g:g}", trained, scale, test_seed, demand, max_green_s=g))
    for controller in sec.controllers:
        for test_seed in sec.test_seeds_of(scale):
            for g in sec.max_green_s:
                runs.append(_controller(f"sensitivity/controllers/{controller}/seed{test_seed}/max_green_{g:g}", controller, scale, test_seed, demand, max_green_s=g))
    return runs


def _tsne(sec: TsnePlan, scale: Scale, demand: dict[str, Any]) -> list[RunSpec]:
    runs = []
    for config in sec.configs:
        for seed, test_seed in sec.pairs_of(scale):
            trained = training_key(config, "s2r2l", seed)
            runs.append(_train(config, "s2r2l", seed, scale, trained, demand))
            runs.append(_evaluate(f"tsne/{config}/s2r2l/seed{test_seed}", trained, scale, test_seed, demand, record_activations=True))
    return runs


def experiment_runs(name: str, scale: Scale, plan: Plan) -> list[RunSpec]:
    """The runs of one experiment, including the trainings its evaluations need."""
    if name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment '{name}'; choose one of {', '.join(EXPERIMENTS)} or all")
    if name == "calibration":
        return calibration_runs(scale, plan)
    if name == "networks":
        return network_runs(scale, plan)
    if name == "resco":  # its own maps, seeds and episode lengths: the plan's [scenario] does not apply
        return resco_runs(scale, plan.section("resco"))
    if name == "resco-search":  # never on [resco]'s test seeds
        return resco_search_runs(scale, plan.section("resco-search"), plan.resco.test_seeds if plan.resco is not None else TEST_SEEDS)
    sec = plan.section(name)
    demand = plan.scenario.demand()
    if name == "sim2real":
        return sim2real_runs(scale, sec, demand)
    build = {"weights": _weights, "training": _training, "testing": _testing, "fullscale": _testing, "sensitivity": _sensitivity, "tsne": _tsne}[name]
    return build(sec, scale, demand)


# "all" runs the scheme comparison first, so that an interrupted sweep has its main results
# (section 5.6 and the networks; sim2real, resco and resco-search are run by name)
ALL_ORDER = ("calibration", "testing", "training", "sensitivity", "tsne", "weights", "networks")


def plan_runs(names: list[str], scale: Scale, plan: Plan) -> list[RunSpec]:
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
