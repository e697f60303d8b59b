"""Run one episode of a rule-based controller and write its metrics.

A run folder holds ``config.json`` (everything needed to repeat the run), ``metrics.csv`` (one row
per control step after the warm-up) and ``summary.json`` (episode means, trip-level delay,
throughput, backlog and dropped vehicles, per-intersection table).
"""

from __future__ import annotations

import platform
from pathlib import Path
from typing import Any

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


def evaluate_controller(
    controller: Any,
    controller_name: str,
    scenario: Any,
    config: EnvConfig,
    out_dir: str | Path,
    progress: bool = True,
    overwrite: bool = False,
) -> dict[str, Any]:
    """Run one episode with ``controller`` and write the run folder; return the summary.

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
        "sb3_tsc_version": __version__,
        "sumo_version": _sumo_version(),
        "python": platform.python_version(),
    }
    write_json(out / "config.json", run_config)
    recorder = EpisodeRecorder(env.possible_agents)
    bar = None
    try:
        env.reset(seed=config.seed)
        run_config["sumo_seed"] = env.episode_seed
        write_json(out / "config.json", run_config)
        controller.reset(env)
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=config.episode_s, initial=env.time_s, unit="sim s", desc=controller_name, leave=False)
        while env.agents:
            env.step(controller.act(env))
            recorder.record(env.step_metrics)
            if bar is not None:
                bar.n = env.time_s
                bar.set_postfix(delay=f"{env.step_metrics['avg_delay_s']:.0f}s", queue=int(env.step_metrics["queue_veh"]))
                bar.refresh()
    finally:
        if bar is not None:
            bar.close()
        env.close()  # flushes SUMO's tripinfo output
    recorder.write_csv(out / "metrics.csv")
    trips = trip_statistics(env.tripinfo_file, recorder.rows[-1]["dropped"], config.max_depart_delay_s)
    summary = {"controller": controller_name, **recorder.summary(trips)}
    write_json(out / "summary.json", summary)
    return summary
