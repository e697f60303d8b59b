"""Run several controllers on the same scenario, seed and demand, and tabulate them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError
from sb3_tsc.metrics import atomic_write_text
from sb3_tsc.report import comparison_csv, comparison_markdown, comparison_text
from sb3_tsc.runner.evaluate import evaluate_controller


def compare_controllers(
    controllers: dict[str, Any],
    scenario: Any,
    config: EnvConfig,
    out_dir: str | Path,
    progress: bool = True,
    overwrite: bool = False,
    echo: bool = True,
) -> list[dict[str, Any]]:
    """Evaluate each controller in ``out_dir/<name>/`` and write ``comparison.{md,csv}``.

    Parameters
    ----------
    controllers:
        Name -> controller.
    scenario, config:
        Shared by every run (same demand draw: same seed).
    out_dir:
        Parent folder of the runs.
    """
    out = Path(out_dir)
    if (out / "comparison.md").exists() and not overwrite:
        raise ConfigError(f"'{out}' already holds a comparison; choose another --out or pass --overwrite")
    out.mkdir(parents=True, exist_ok=True)
    summaries = []
    for name, controller in controllers.items():
        summary = evaluate_controller(controller, name, scenario, config, out / name, progress, overwrite)
        summaries.append(summary)
        if echo:
            print(
                f"{name}: avg delay {summary['mean_avg_delay_s']:.1f} s, queue {summary['mean_queue_veh']:.1f} veh, "
                f"fuel {summary['mean_fuel_ml_s']:.1f} ml/s, throughput {summary['throughput_veh_h']:.0f} veh/h, "
                f"dropped {summary['dropped']}",
                flush=True,
            )
    scale = (
        f"Scale: one episode of {config.episode_s:g} simulated s ({config.warmup_s:g} s warm-up not recorded), "
        f"seed {config.seed}, scenario {scenario.describe().get('kind')}"
    )
    md = comparison_markdown(summaries) + "\n" + scale + "\n"
    atomic_write_text(out / "comparison.md", md)
    atomic_write_text(out / "comparison.csv", comparison_csv(summaries))
    if echo:
        print()
        print(comparison_text(summaries))
        print(scale)
        print(f"written: {out / 'comparison.md'}")
    return summaries
