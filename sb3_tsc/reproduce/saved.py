"""Run folders made with other settings than the plan gives their runs now.

A rerun skips a finished run and resumes an interrupted training from its checkpoint, with the
settings it started with; so before any run starts, every existing run folder of the set is
compared with what the plan (and the training configurations) give it now, and a difference is
refused in one line naming the run, the setting and both values.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.checks import shown
from sb3_tsc.reproduce.run_configs import run_config
from sb3_tsc.reproduce.specs import RunSpec
from sb3_tsc.scenario.benchmark_maps import benchmark_map


def check_folders(runs: list[RunSpec], root: str | Path, configs_dir: Path | None = None) -> None:
    """Refuse the run set if any of its existing run folders was made with other settings
    (:func:`check_settings`), before any run starts."""
    for run in runs:
        check_settings(Path(root), run, configs_dir)


def check_settings(root: Path, run: RunSpec, configs_dir: Path | None = None) -> None:
    """Raise ``ConfigError`` if ``root/<run.key>`` was made with other settings than ``run`` has now.

    A finished or failed run is compared by the parameters its ``run.json`` saved; a training,
    finished or not, also by its ``config.json`` (a rerun resumes it from its checkpoint with the
    settings it started with, so a changed plan would mix two settings in one run). Interrupted
    evaluations leave neither behind that a rerun would keep: they run again from the start.
    """
    folder = Path(root) / run.key
    marker = folder / "run.json"
    if marker.is_file():
        saved = _jsonable(json.loads(marker.read_text()).get("params"))
        change = first_change(saved, _jsonable(run.params))
        if change is not None:
            path, old, new = change
            raise ConfigError(
                f"run '{run.key}' in '{root}' was made with {path} = {_shown(old)}, but the plan now gives {_shown(new)}; "
                "restore the plan's value, or choose another --out"
            )
    if run.kind == "train" and configs_dir is not None and (folder / "config.json").is_file():
        saved = _jsonable(json.loads((folder / "config.json").read_text())["train"])
        expected = _jsonable(run_config(run, Path(root), Path(configs_dir)).to_dict())
        if saved.get("algorithm") == "ppo" and expected.get("algorithm") == "ppo":
            saved, expected = ({k: v for k, v in d.items() if k != "learner"} for d in (saved, expected))  # DQN settings: unused
        change = first_change(saved, expected, saved_only=True)
        if change is not None:
            path, old, new = change
            changed = sorted(k for k in saved if first_change(saved[k], expected.get(k), k, saved_only=True))
            source = "the plan" if _set_by_plan(path, run) else f"{run.params['config']}.toml"
            verb = "trained" if marker.is_file() else "started"
            raise ConfigError(
                f"run '{run.key}' in '{root}' was {verb} with other settings than {source} gives now ({', '.join(changed)}): "
                f"{path} was {_shown(old)}, is now {_shown(new)}; restore {source}'s value, or choose another --out "
                "(or remove the folder: it runs again, and the runs that use it)"
            )
    if run.kind == "controller" and configs_dir is not None and (folder / "config.json").is_file():
        # the env settings the plan does not name (a drop limit, detection range, ...) come from
        # today's defaults: a folder made under other defaults is not today's run
        saved = _jsonable(json.loads((folder / "config.json").read_text()).get("eval", {}).get("env", {}))
        expected = _jsonable(run_config(run, Path(root), Path(configs_dir)).to_dict()["env"])
        change = first_change(saved, expected, "env", saved_only=True)
        if change is not None:
            path, old, new = change
            raise ConfigError(
                f"run '{run.key}' in '{root}' was made with {path} = {_shown(old)}, but today's defaults give {_shown(new)}; "
                "remove the folder to run it again (or choose another --out)"
            )


# the settings of a training that the plan gives (the others come from its configuration file)
PLAN_SETTINGS = ("scheme", "seed", "episodes", "self_weight", "env.episode_s", "scenario")
UNSET = object()


def _set_by_plan(path: str, run: RunSpec) -> bool:
    given = [*PLAN_SETTINGS, *_dotted(run.params.get("overrides", {}))]
    if "map" in run.params:  # a benchmark map's protocol is the plan's setting too, not the configuration's
        given += [f"env.{p}" for p in _dotted(benchmark_map(run.params["map"]).env_settings())]
    return any(path == p or path.startswith(p + ".") for p in given)


def _dotted(tree: dict[str, Any], prefix: str = "") -> list[str]:
    """The dotted paths of the leaves of a nested dict."""
    paths = []
    for key, value in tree.items():
        path = f"{prefix}{key}"
        paths += _dotted(value, path + ".") if isinstance(value, dict) else [path]
    return paths


def first_change(saved: Any, expected: Any, path: str = "", saved_only: bool = False) -> tuple[str, Any, Any] | None:
    """The first setting that differs: ``(dotted path, saved value, expected value)``, or None.

    With ``saved_only``, only the keys the saved side has count: settings added since keep the
    earlier behaviour at their defaults.
    """
    if isinstance(saved, dict) and isinstance(expected, dict):
        keys = list(saved) if saved_only else list(dict.fromkeys([*saved, *expected]))
        for key in keys:
            sub = f"{path}.{key}" if path else str(key)
            later = expected.get(key) if saved_only else expected.get(key, UNSET)
            found = first_change(saved.get(key, UNSET), later, sub, saved_only)
            if found is not None:
                return found
        return None
    return None if saved == expected else (path or "its settings", saved, expected)


def _shown(value: Any) -> str:
    return "unset" if value is UNSET else shown(value)


def _jsonable(data: Any) -> Any:
    """``data`` as a run folder's JSON holds it, so saved and expected settings compare: JSON
    types, and NaN and infinities as None (strict JSON has no such numbers and writes them as
    null; files written before hold them as numbers)."""
    if isinstance(data, float) and not math.isfinite(data):
        return None
    if isinstance(data, Mapping):
        return {str(k): _jsonable(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [_jsonable(v) for v in data]
    return data
