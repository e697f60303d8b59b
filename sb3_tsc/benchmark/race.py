"""The race section: how many minutes of training until validation first beats Max Pressure.

Max Pressure runs the training's validation episode (the train demand or the map's hour, the
run's validation seed: never a test seed); then the training runs, validating every few
episodes, for at most a given number of episodes. The section prints, for the tuned S2R2L
training on the thesis grid (against edge Max Pressure, the thesis's benchmark) and for
``resco-dqn`` on each chosen benchmark map (against lane Max Pressure, RESCO's counterpart), the
training wall time (its episodes, validation excluded) until the first validation trip delay at
or below Max Pressure's, or that none did.
"""

from __future__ import annotations

import csv
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.timing import in_child
from sb3_tsc.benchmark.training import map_config, map_training, thesis_training


def race(config_dict: dict[str, Any], controller: str, work: str) -> dict[str, Any]:
    """Child process: ``controller`` on the training's validation episode, then the training;
    its validations and the training minutes before each."""
    import torch

    torch.set_num_threads(1)
    from sb3_tsc.runner import EvalConfig, TrainConfig, evaluate, train

    config = TrainConfig.from_dict(config_dict)
    env = replace(config.env, seed=config.validation_seed)
    rule = evaluate(EvalConfig(env=env, scenario=config.training_scenario(), controller=controller), Path(work) / controller, progress=False)
    train(config, Path(work) / "training", progress=False, echo=False)
    with (Path(work) / "training" / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    minutes, validations = 0.0, []
    for r in rows:
        minutes += float(r["wall_s"]) / 60
        if r.get("val_trip_delay_s"):
            validations.append((int(r["episode"]) + 1, minutes, float(r["val_trip_delay_s"])))
    return {"rule_s": float(rule["trip_delay_s"]), "validations": validations, "episodes": len(rows)}


def first_beat(result: dict[str, Any]) -> tuple[int, float, float] | None:
    """(episodes, training minutes, trip delay) of the first validation at or below the rule's delay."""
    return next((v for v in result["validations"] if v[2] <= result["rule_s"]), None)


def section_race(seconds: float, episodes: int, every: int, maps: list[str], seed: int) -> None:
    """Print the race section: the thesis grid's tuned S2R2L training and the maps' configuration
    (:func:`~sb3_tsc.benchmark.training.map_config`) on ``maps``."""
    print(f"\n== race: training minutes (episodes' wall, validation excluded) until validation first beats Max Pressure")
    print(f"   (validation every {every} episodes, at most {episodes}; trip delay on the run's validation episode)")
    print(f"{'training':<44}{'Max Pressure s':>15}{'first beaten':>14}{'minutes':>9}{'delay s':>9}  validations (episodes: delay s)")
    runs = [("thesis grid, tuned S2R2L", thesis_training(seconds, episodes, seed), "max-pressure")]
    config_name = map_config()
    runs += [(f"{m}, {config_name}", map_training(m, episodes, seed, config_name), "max-pressure-lane") for m in maps]
    with tempfile.TemporaryDirectory() as work:
        for k, (name, config, controller) in enumerate(runs):
            config = config.with_overrides(validation_every=every)
            r = in_child(race, config.to_dict(), controller, str(Path(work) / str(k)))
            beat = first_beat(r)
            shown = ", ".join(f"{e}: {d:.1f}" for e, _, d in r["validations"])
            if beat is None:
                print(f"{name[:43]:<44}{r['rule_s']:>15.1f}{'not in ' + str(r['episodes']):>14}{'-':>9}{'-':>9}  {shown}", flush=True)
            else:
                print(f"{name[:43]:<44}{r['rule_s']:>15.1f}{'after ' + str(beat[0]):>14}{beat[1]:>9.1f}{beat[2]:>9.1f}  {shown}", flush=True)
