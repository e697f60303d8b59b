"""Run several controllers on the same scenario, seed and demand, and tabulate them."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError
from sb3_tsc.metrics import atomic_write_text
from sb3_tsc.report import comparison_csv, comparison_markdown, comparison_text
from sb3_tsc.runner.eval_config import EvalConfig
from sb3_tsc.runner.evaluation import evaluate
from sb3_tsc.runner.folders import run_folder


def compare_controllers(
    config: EvalConfig,
    controllers: list[str],
    out_dir: str | Path,
    progress: bool = True,
    overwrite: bool = False,
    echo: bool = True,
) -> list[dict[str, Any]]:
    """Evaluate each controller in ``out_dir/<name>/`` and write ``comparison.{md,csv}``.

    Parameters
    ----------
    config:
        Scenario, episode and seed shared by every run (same demand draw: same seed); its
        ``controller`` is replaced by each of ``controllers``.
    controllers:
        Controller names, each once (each run is written to ``out_dir/<name>/``).
    out_dir:
        Parent folder of the runs.

    Raises :class:`~sb3_tsc.errors.ConfigError`, before anything runs or is written, for an unknown
    name, a name given twice, or no name at all.
    """
    if not controllers:
        raise ConfigError("no controllers to compare; name at least one, e.g. --controllers max-pressure fixed-time")
    runs = [replace(config, controller=name, label=None) for name in controllers]  # an unknown name fails here
    repeated = [f"{name} is named {'twice' if n == 2 else f'{n} times'}" for name, n in Counter(controllers).items() if n > 1]
    if repeated:
        # one folder per name: a second run of a name would find the first one's finished folder
        raise ConfigError(f"{', '.join(repeated)} in --controllers; name each controller once")
    with run_folder(out_dir, "comparison", overwrite) as out:
        return _compare(config, runs, out, progress, overwrite, echo)


def _compare(config: EvalConfig, runs: list[EvalConfig], out: Path, progress: bool, overwrite: bool, echo: bool) -> list[dict[str, Any]]:
    """The runs of :func:`compare_controllers` and their table, in the claimed folder ``out``."""
    summaries = []
    for run in runs:
        summary = evaluate(run, out / run.controller, progress, overwrite)
        summaries.append(summary)
        if echo:
            print(
                f"{run.controller}: avg delay {summary['mean_avg_delay_s']:.1f} s, queue {summary['mean_queue_veh']:.1f} veh, "
                f"fuel {summary['mean_fuel_ml_s']:.1f} ml/s, throughput {summary['throughput_veh_h']:.0f} veh/h, "
                f"dropped {summary['dropped']}",
                flush=True,
            )
    env = config.env
    kind = "files" if config.scenario.uses_files else "grid"
    scale = f"Scale: one episode of {env.episode_s:g} simulated s ({env.warmup_s:g} s warm-up not recorded), seed {env.seed}, scenario {kind}"
    md = comparison_markdown(summaries) + "\n" + scale + "\n"
    atomic_write_text(out / "comparison.md", md)
    atomic_write_text(out / "comparison.csv", comparison_csv(summaries))
    if echo:
        print()
        print(comparison_text(summaries))
        print(scale)
        print(f"written: {out / 'comparison.md'}")
    return summaries
