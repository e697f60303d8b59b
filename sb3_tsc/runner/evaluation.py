"""Evaluation: one recorded episode of a rule-based controller or of trained learners (greedy).

A run folder holds ``config.json`` (everything needed to repeat the run), ``metrics.csv`` (one row
per control step after the warm-up) and ``summary.json`` (episode means, trip-level delay,
throughput, backlog and dropped vehicles, per-intersection table).
"""

from __future__ import annotations

import platform
from pathlib import Path
from typing import Any, Callable

from sb3_tsc import __version__
from sb3_tsc.controllers import make_controller as make_named_controller
from sb3_tsc.errors import ConfigError, OutputError
from sb3_tsc.metrics import EpisodeRecorder, write_json
from sb3_tsc.trips import correct_drops, dropped_due_times, trip_statistics
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.eval_config import EvalConfig
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.folders import run_folder
from sb3_tsc.runner.modes import training_mode
from sb3_tsc.scenario import ScenarioConfig


def _sumo_version() -> str:
    try:
        import sumolib

        return str(getattr(sumolib, "__version__", "unknown"))
    except ImportError:
        return "unknown"


def run_episode(
    env: Any,
    choose: Callable[[dict[str, Any]], dict[str, int]],
    label: str,
    out: Path,
    run_config: dict[str, Any],
    seed: int,
    progress: bool = True,
    on_reset: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Run one recorded episode of ``env`` (a TrafficSignalEnv, maybe wrapped) and write its files.

    Parameters
    ----------
    env:
        The env stack; metrics come from ``env.unwrapped``.
    choose:
        Observations -> stage request per agent.
    label:
        Name saved in the summary.
    out:
        Run folder (already prepared).
    run_config:
        Saved as ``config.json`` (with the SUMO seed added).
    seed:
        Episode seed.
    on_reset:
        Called after the reset (e.g. to reset a controller).
    """
    base = env.unwrapped
    write_json(out / "config.json", run_config)
    recorder = EpisodeRecorder(base.possible_agents)
    bar = None
    try:
        obs, _infos = env.reset(seed=seed)
        run_config["sumo_seed"] = base.episode_seed
        write_json(out / "config.json", run_config)
        if on_reset is not None:
            on_reset()
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=base.config.episode_s, initial=base.elapsed_s, unit="sim s", desc=label, leave=False, disable=None)  # None: no bar in a log file
        while base.agents:
            obs, *_rest = env.step(choose(obs))
            recorder.record(base.step_metrics)
            if bar is not None:
                bar.n = base.elapsed_s
                bar.set_postfix(delay=f"{base.step_metrics['avg_delay_s']:.0f}s", queue=int(base.step_metrics["queue_veh"]))
                bar.refresh()
    finally:
        if bar is not None:
            bar.close()
        env.close()  # flushes SUMO's tripinfo and summary outputs
    correct_drops(recorder.rows, base.sumo_summary_file)
    recorder.write_csv(out / "metrics.csv")
    last = recorder.rows[-1]
    dropped_due_s = dropped_due_times(base.sumo_summary_file, base.config.max_depart_delay_s)
    trips = trip_statistics(base.tripinfo_file, last["time_s"], dropped_due_s, arrived=int(last["arrived"]))
    summary = {"controller": label, **recorder.summary(trips, begin_s=base.begin_s)}
    write_json(out / "summary.json", summary)
    return summary


def _provenance() -> dict[str, str]:
    return {"sb3_tsc_version": __version__, "sumo_version": _sumo_version(), "python": platform.python_version()}


def make_controller(config: EvalConfig) -> Any:
    """The rule-based controller an evaluation names (the random one seeded with the episode's seed)."""
    settings = {"fixed-time": {"cycle_s": config.cycle_s}, "random": {"seed": config.env.seed}}
    return make_named_controller(config.controller, **settings.get(config.controller, {}))


def checkpoint_config(
    checkpoint: str | Path,
    demand: str | None = None,
    scenario: ScenarioConfig | None = None,
    env: dict[str, Any] | None = None,
    label: str | None = None,
    record_activations: bool = False,
) -> EvalConfig:
    """The :class:`EvalConfig` of a greedy evaluation of a training run's learners.

    ``checkpoint`` is a training run folder (its latest checkpoint is used) or a checkpoint
    folder; the other arguments are those of :meth:`EvalConfig.for_checkpoint`.
    """
    from sb3_tsc.runner.checkpoint import load_runner_state, resolve_checkpoint, saved_config

    ckpt = resolve_checkpoint(checkpoint)
    train = saved_config(load_runner_state(ckpt), ckpt)
    return EvalConfig.for_checkpoint(ckpt, train, demand, scenario, env, label, record_activations)


def evaluate(config: EvalConfig, out_dir: str | Path, progress: bool = True, overwrite: bool = False, factory: EnvFactory | None = None) -> dict[str, Any]:
    """Run one recorded evaluation episode and write its run folder; return the summary.

    Parameters
    ----------
    config:
        What to evaluate, on which scenario and episode (see :class:`EvalConfig`).
    out_dir:
        Run folder: ``config.json``, ``metrics.csv``, ``summary.json``, ``sumo/``.
    progress:
        Show a progress bar over simulated time.
    overwrite:
        Allow writing over a finished run in ``out_dir``.
    factory:
        Builds the env (default: the traffic-signal env with a Max Pressure warm-up).
    """
    factory = factory or EnvFactory()
    if config.checkpoint is not None:
        return _evaluate_learners(config, out_dir, progress, overwrite, factory)
    scenario = config.scenario.build()  # files are checked before anything is written
    controller = make_controller(config)
    with run_folder(out_dir, "evaluation", overwrite) as out:
        env = factory.env(scenario, config.env, work_dir=out / "sumo")
        if hasattr(controller, "prepare"):
            controller.prepare(env)
        run_config = {
            "controller": config.name,
            "controller_settings": {k: v for k, v in vars(controller).items() if not k.startswith("_") and k != "rng"},
            "env": config.env.to_dict(),
            "scenario": env.scenario.describe(),
            "eval": config.to_dict(),
            **_provenance(),
        }
        return run_episode(
            env, lambda _obs: controller.act(env), config.name, out, run_config, config.env.seed, progress, lambda: controller.reset(env)
        )


def _evaluate_learners(config: EvalConfig, out_dir: str | Path, progress: bool, overwrite: bool, factory: EnvFactory) -> dict[str, Any]:
    """Greedy evaluation of the learners of ``config.checkpoint``: no exploration, dropout off
    (PPO agents: as ``ppo.evaluation_actions`` says, by default drawn from their policies with a
    generator seeded by the episode's seed)."""
    # torch and SB3 only when learners are evaluated
    from sb3_tsc.runner.checkpoint import load_runner_state, resolve_checkpoint, saved_config

    ckpt = resolve_checkpoint(config.checkpoint)
    state = load_runner_state(ckpt)
    train_cfg = saved_config(state, ckpt)
    scenario = config.scenario.build()  # files are checked before anything is written
    if Path(out_dir).resolve() in (ckpt.resolve(), *ckpt.resolve().parents):
        raise OutputError(f"the checkpoint '{ckpt}' lies inside --out '{out_dir}'; write the evaluation into another folder")
    with run_folder(out_dir, "evaluation", overwrite) as out:
        return _run_learners(config, ckpt, state, train_cfg, scenario, out, progress, factory)


def _run_learners(config: EvalConfig, ckpt: Path, state: dict[str, Any], train_cfg: TrainConfig, scenario: Any, out: Path, progress: bool, factory: EnvFactory) -> dict[str, Any]:
    """The evaluation episode of :func:`_evaluate_learners`, in its claimed folder ``out``."""
    import numpy as np

    from sb3_tsc.runner.checkpoint import load_weights

    mode = training_mode(train_cfg)
    env = factory.evaluation(train_cfg, scenario, config.env, out / "sumo")
    agents = list(env.unwrapped.possible_agents)
    saved = sorted(p.stem for p in (ckpt / "learners").glob("*.zip"))
    if not mode.shared and saved != sorted(agents):
        env.close()
        extra, missing = sorted(set(saved) - set(agents)), sorted(set(agents) - set(saved))
        if not extra:  # the same lights, but files are gone
            raise ConfigError(
                f"checkpoint '{ckpt}' lacks the learner file(s) {', '.join(f'learners/{a}.zip' for a in missing[:5])}; "
                "it is incomplete: evaluate another checkpoint of the run, or train again"
            )
        raise ConfigError(
            f"checkpoint '{ckpt}' has learners for other traffic lights than this scenario (only in the checkpoint: {extra[:5]}, "
            f"only in the scenario: {missing[:5]}); evaluate it on the scenario it was trained on"
        )
    try:
        mode.check_evaluation(config)
    except ConfigError:
        env.close()
        raise
    learners = load_weights(ckpt, mode.learner_spaces({a: (env.observation_space(a), env.action_space(a)) for a in agents}), train_cfg)
    nets = mode.by_agent(learners, agents)
    greedy = mode.greedy(learners, agents, train_cfg, config.env.seed)

    recorded: dict[str, list] = {}

    def choose(obs):
        actions = greedy(obs)
        if config.record_activations:
            for a in agents:
                features = nets[a].first_layer_activations(obs[a][None])[0]
                recorded.setdefault(f"{a}/features", []).append(features)
                recorded.setdefault(f"{a}/stage", []).append(actions[a])
        return actions

    run_config = {
        "controller": config.name,
        "checkpoint": str(ckpt),
        "trained_episodes": state["episodes_done"],
        "train": train_cfg.to_dict(),
        "env": config.env.to_dict(),
        "scenario": env.unwrapped.scenario.describe(),
        "eval": config.to_dict(),
        **_provenance(),
    }
    summary = run_episode(env, choose, config.name, out, run_config, config.env.seed, progress)
    if config.record_activations:
        np.savez_compressed(out / "activations.npz", **{k: np.asarray(v) for k, v in recorded.items()})
    return summary
