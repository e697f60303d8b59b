"""RESCO's benchmark maps as a run set: every controller and learner under each map's protocol.

Per map of ``[resco]`` (``experiments/configs/reproduce.toml``), :func:`resco_runs` gives:

* ``resco/<map>/controllers/<controller>/seed<k>``: each rule-based controller on each test seed;
* ``resco/<map>/<config>/seed<s>/train``: each training configuration with each training seed,
  validating on its own validation seed (never a test seed) and keeping its best learners in ``best/``;
* ``resco/<map>/<config>/seed<s>/test-best/seed<k>`` and ``.../test-final/seed<k>``: greedy test
  episodes of those best learners and of the final ones, on every test seed.

Every run simulates the map (``ScenarioConfig(benchmark_map=...)``) under its protocol
(:meth:`~sb3_tsc.scenario.benchmark_maps.BenchmarkMap.env_settings`: its control step and
yellow, a maximum green, no warm-up, no vehicle dropped, no teleport); an episode length of ``"hour"`` is the
map's own hour, read from its ``.sumocfg`` when the run starts.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.resco_plan import HOUR, RescoPlan
from sb3_tsc.reproduce.specs import RunSpec, Scale
from sb3_tsc.runner import EvalConfig, ScenarioConfig, TrainConfig, checkpoint_config, load_config
from sb3_tsc.runner.config import merged
from sb3_tsc.scenario.benchmark_maps import benchmark_map

ROOT = "resco"
TESTS = ("test-best", "test-final")
"""The two greedy tests of a training: its ``best/`` learners (lowest validation trip delay) and its last."""


def controller_key(map_name: str, controller: str, seed: int) -> str:
    return f"{ROOT}/{map_name}/controllers/{controller}/seed{seed}"


def train_key(map_name: str, config: str, seed: int) -> str:
    return f"{ROOT}/{map_name}/{config}/seed{seed}/train"


def test_key(map_name: str, config: str, train_seed: int, test: str, seed: int) -> str:
    return f"{ROOT}/{map_name}/{config}/seed{train_seed}/{test}/seed{seed}"


def resco_runs(scale: Scale, sec: RescoPlan) -> list[RunSpec]:
    """Every run of ``[resco]`` at ``scale`` (see the module's description)."""
    seconds = sec.episode_s_at(scale)
    every = sec.validation_every_at(scale)
    overrides = {} if every is None else {"overrides": {"validation_every": every}}
    runs: list[RunSpec] = []
    for m in sec.maps:
        for controller in sec.controllers:
            for k in sec.test_seeds:
                runs.append(RunSpec(controller_key(m, controller, k), "controller", {"controller": controller, "seconds": seconds, "seed": k, "map": m}))
        for config in sec.configs:
            for s in sec.train_seeds:
                trained = train_key(m, config, s)
                params = {"config": config, "seed": s, "episodes": sec.train_episodes_at(scale), "episode_s": seconds, "map": m, **overrides}
                runs.append(RunSpec(trained, "train", params))
                for test in TESTS:
                    checkpoint = f"{trained}/best" if test == "test-best" else trained
                    for k in sec.test_seeds:
                        runs.append(RunSpec(test_key(m, config, s, test, k), "evaluate", {"checkpoint": checkpoint, "seconds": seconds, "seed": k, "map": m}, (trained,)))
    return runs


def episode_length(seconds: float | str, scenario: ScenarioConfig) -> float:
    """``seconds``, or the map's own hour for ``"hour"``."""
    if seconds != HOUR:
        return float(seconds)
    horizon = scenario.horizon()
    if horizon is None:
        raise ConfigError(f"benchmark map '{scenario.benchmark_map}' gives no episode length; give [resco] episode_s in seconds")
    return float(horizon[0])


def protocol_env(params: dict[str, Any], seconds: float, seed: int | None = None) -> dict[str, Any]:
    """The map's protocol (``EnvConfig.from_dict`` changes) with the run's episode length and seed."""
    run = {"episode_s": seconds} if seed is None else {"episode_s": seconds, "seed": seed}
    return merged(benchmark_map(params["map"]).env_settings(), run)


def resco_run_config(run: RunSpec, root: Path, configs_dir: Path) -> TrainConfig | EvalConfig:
    """The typed configuration of a run of :func:`resco_runs`.

    Parameters
    ----------
    run:
        The run (its ``params`` name the map, the episode length and the seed).
    root:
        Results root (the trainings whose learners are tested are under it).
    configs_dir:
        Folder of the training configurations.
    """
    p = run.params
    scenario = ScenarioConfig(benchmark_map=p["map"])
    if run.kind == "train":
        config = load_config(Path(configs_dir) / f"{p['config']}.toml")
        env = protocol_env(p, episode_length(p["episode_s"], scenario))
        config = config.with_overrides(seed=p["seed"], episodes=p["episodes"], env=env).with_overrides(**p.get("overrides", {}))
        if config.validation_every == 0:  # test-best needs the learners kept by validation
            raise ConfigError(f"{p['config']}.toml never validates (validation_every = 0); set validation_every there, or [resco] validation_every")
        return replace(config, scenario=scenario)
    env = protocol_env(p, episode_length(p["seconds"], scenario), p["seed"])
    if run.kind == "evaluate":
        return checkpoint_config(Path(root) / p["checkpoint"], scenario=scenario, env=env)
    if run.kind == "controller":
        return EvalConfig(env=EnvConfig.from_dict(env), scenario=scenario, controller=p["controller"])
    raise ValueError(f"unknown run kind {run.kind!r}")
