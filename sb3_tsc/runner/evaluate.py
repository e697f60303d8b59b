"""Run one episode of a rule-based controller and write its metrics.

A run folder holds ``config.json`` (everything needed to repeat the run), ``metrics.csv`` (one row
per control step after the warm-up) and ``summary.json`` (episode means, trip-level delay,
throughput, backlog and dropped vehicles, per-intersection table).
"""

from __future__ import annotations

import platform
from pathlib import Path
from typing import Any, Callable

from sb3_tsc import __version__
from sb3_tsc.env import EnvConfig, TrafficSignalEnv
from sb3_tsc.errors import ConfigError
from sb3_tsc.metrics import EpisodeRecorder, trip_statistics, write_json


def prepare_out_dir(out_dir: str | Path, overwrite: bool = False) -> Path:
    """Create ``out_dir``; refuse to write over an earlier run's results unless asked to."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output path '{out}' is a file; give a folder for --out")
    if (out / "summary.json").exists() and not overwrite:
        raise ConfigError(f"'{out}' already holds a finished run; choose another --out or pass --overwrite")
    out.mkdir(parents=True, exist_ok=True)
    return out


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

            bar = tqdm(total=base.config.episode_s, initial=base.time_s, unit="sim s", desc=label, leave=False)
        while base.agents:
            obs, *_rest = env.step(choose(obs))
            recorder.record(base.step_metrics)
            if bar is not None:
                bar.n = base.time_s
                bar.set_postfix(delay=f"{base.step_metrics['avg_delay_s']:.0f}s", queue=int(base.step_metrics["queue_veh"]))
                bar.refresh()
    finally:
        if bar is not None:
            bar.close()
        env.close()  # flushes SUMO's tripinfo output
    recorder.write_csv(out / "metrics.csv")
    trips = trip_statistics(base.tripinfo_file, recorder.rows[-1]["dropped"], base.config.max_depart_delay_s)
    summary = {"controller": label, **recorder.summary(trips)}
    write_json(out / "summary.json", summary)
    return summary


def _provenance() -> dict[str, str]:
    return {"sb3_tsc_version": __version__, "sumo_version": _sumo_version(), "python": platform.python_version()}


def evaluate_controller(
    controller: Any,
    controller_name: str,
    scenario: Any,
    config: EnvConfig,
    out_dir: str | Path,
    progress: bool = True,
    overwrite: bool = False,
) -> dict[str, Any]:
    """Run one episode with a rule-based ``controller`` and write the run folder; return the summary.

    Parameters
    ----------
    controller:
        Object with ``reset(env)`` and ``act(env)``.
    controller_name:
        Label saved in the config and summary.
    scenario:
        ``GridScenario`` or ``FileScenario``.
    config:
        Environment settings (episode length, seed, timing...).
    out_dir:
        Run folder.
    progress:
        Show a progress bar over simulated time.
    """
    out = prepare_out_dir(out_dir, overwrite)
    env = TrafficSignalEnv(scenario=scenario, config=config, work_dir=out / "sumo")
    run_config = {
        "controller": controller_name,
        "controller_settings": {k: v for k, v in vars(controller).items() if not k.startswith("_") and k != "rng"},
        "env": config.to_dict(),
        "scenario": scenario.describe(),
        **_provenance(),
    }
    return run_episode(
        env, lambda _obs: controller.act(env), controller_name, out, run_config, config.seed, progress, lambda: controller.reset(env)
    )


def evaluate_checkpoint(
    checkpoint: str | Path,
    out_dir: str | Path,
    demand: str | None = None,
    seconds: float | None = None,
    max_green_s: float | None = None,
    seed: int | None = None,
    progress: bool = True,
    overwrite: bool = False,
    label: str | None = None,
    record_activations: bool = False,
    scenario: Any = None,
) -> dict[str, Any]:
    """Greedy evaluation of trained learners: no exploration, dropout off.

    Parameters
    ----------
    checkpoint:
        A training run folder (its latest checkpoint is used) or a checkpoint folder.
    out_dir:
        Run folder of the evaluation.
    demand:
        Built-in schedule (default: the run's ``eval_demand``, the test demand).
    seconds:
        Episode length (default: the run's).
    max_green_s:
        Override of the maximum green (sensitivity study).
    seed:
        Episode seed (default: the run's seed).
    label:
        Name in the summary (default: the scheme, e.g. ``s2r2l``).
    record_activations:
        Save every agent's first-layer activations and chosen stage at each control step to
        ``activations.npz`` (keys ``<agent>/features``, ``<agent>/stage``), e.g. for t-SNE.
    scenario:
        The scenario the learners were trained on, when it is not the built-in grid (``demand``
        is then ignored).
    """
    import numpy as np

    from sb3_tsc.runner.checkpoint import load_learners, load_runner_state, resolve_checkpoint
    from sb3_tsc.runner.config import TrainConfig
    from sb3_tsc.runner.train import SHARED, shared_env_stack
    from sb3_tsc.scenario import GridScenario, GridSpec, schedule_by_name
    from wrappers import apply_scheme

    ckpt = resolve_checkpoint(checkpoint)
    state = load_runner_state(ckpt)
    train_cfg = TrainConfig.from_dict(state["config"])
    env_changes: dict[str, Any] = {}
    if seconds is not None:
        env_changes["episode_s"] = float(seconds)
    if max_green_s is not None:
        env_changes["timing"] = {**train_cfg.env.timing.__dict__, "max_green_s": float(max_green_s)}
    env_cfg = EnvConfig.from_dict({**train_cfg.env.to_dict(), **env_changes, "seed": train_cfg.seed if seed is None else seed})
    demand = demand or train_cfg.eval_demand
    if scenario is None:
        scenario = GridScenario(spec=GridSpec(rows=train_cfg.rows, cols=train_cfg.cols), demand=schedule_by_name(demand))
    out = prepare_out_dir(out_dir, overwrite)
    base = TrafficSignalEnv(scenario, env_cfg, work_dir=out / "sumo")
    env = apply_scheme(base, train_cfg.scheme, train_cfg.self_weight)
    agents = list(base.possible_agents)
    if train_cfg.learners == SHARED:
        env = shared_env_stack(env, train_cfg.agent_id_feature)
        model = load_learners(ckpt, {SHARED: (env.observation_space(agents[0]), env.action_space(agents[0]))}, load_buffers=False)[SHARED]
        nets = {a: model for a in agents}

        def greedy(obs):
            q = model.q_values(np.stack([obs[a] for a in agents]))
            return {a: int(q[k].argmax()) for k, a in enumerate(agents)}

    else:
        from sb3_tsc.learners.batched import BatchedGreedy

        nets = load_learners(ckpt, {a: (env.observation_space(a), env.action_space(a)) for a in agents}, load_buffers=False)
        greedy = BatchedGreedy(nets).act

    recorded: dict[str, list] = {}

    def choose(obs):
        actions = greedy(obs)
        if record_activations:
            for a in agents:
                features = nets[a].first_layer_activations(obs[a][None])[0]
                recorded.setdefault(f"{a}/features", []).append(features)
                recorded.setdefault(f"{a}/stage", []).append(actions[a])
        return actions

    name = label or train_cfg.scheme
    run_config = {
        "controller": name,
        "checkpoint": str(ckpt),
        "trained_episodes": state["episodes_done"],
        "train": train_cfg.to_dict(),
        "env": env_cfg.to_dict(),
        "scenario": scenario.describe(),
        **_provenance(),
    }
    summary = run_episode(env, choose, name, out, run_config, env_cfg.seed, progress)
    if record_activations:
        np.savez_compressed(out / "activations.npz", **{k: np.asarray(v) for k, v in recorded.items()})
    return summary
