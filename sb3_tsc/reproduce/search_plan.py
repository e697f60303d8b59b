"""``[search]`` of the plan: the search for the tuned configuration (:mod:`sb3_tsc.reproduce.search`).

Checked without Optuna, so a plan loads (and a bad search space is refused) wherever it is read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, ClassVar

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.checks import SEE, from_table, frozen, number, seeds, shown, text, whole
from sb3_tsc.reproduce.sections import config_name
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.wrappers import SCHEMES

RANGE_KEYS = ("low", "high", "log")


@dataclass(frozen=True, kw_only=True)
class SearchPlan:
    """The ``[search]`` section of the plan, checked.

    Parameters
    ----------
    base_config:
        Training configuration the trials start from (a file of the configs folder).
    scheme:
        The scheme trained in every trial.
    trials:
        Number of trials.
    startup_trials:
        Random trials before TPE models the history.
    sampler_seed:
        Seed of the sampler.
    train_seed:
        Trial ``k`` trains with seed ``train_seed + k``.
    validation_seeds:
        Seeds of the train-demand episodes that score a trial (never a training or test seed).
    recheck_top, recheck_seeds:
        How many of the best trials are trained again, and with which seeds.
    throughput_penalty:
        Score charged per unit of throughput share below 0.99 of Max Pressure's.
    space:
        Dotted configuration path -> tuple of choices, or ``{"low", "high", "log"}``.
    fixed:
        Dotted configuration path -> value set in every trial (and in the chosen configuration).
    """

    TABLE: ClassVar[str] = "[search]"
    space: Mapping[str, Any]
    base_config: str = "tuned"
    scheme: str = "s2r2l"
    trials: int = 32
    startup_trials: int = 8
    sampler_seed: int = 0
    train_seed: int = 1000
    validation_seeds: tuple[int, ...] = (2001, 2002)
    recheck_top: int = 3
    recheck_seeds: tuple[int, ...] = (1101, 1102)
    throughput_penalty: float = 10.0
    fixed: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        w = self.TABLE
        if not isinstance(self.space, Mapping) or not self.space:
            raise ConfigError("[search] has no [search.space] of settings to search; add one (see experiments/configs/reproduce.toml)")
        if not isinstance(self.fixed, Mapping):
            raise ConfigError(f"[search] fixed = {shown(self.fixed)} is not a table; write [search.fixed] with dotted settings")
        for path, value in self.fixed.items():
            check_config_path(path, "[search.fixed]")
            if isinstance(value, (Mapping, list, tuple)):
                raise ConfigError(f"[search.fixed] {path} = {shown(value)} is not one value; give the value every trial sets")
        values = {
            "base_config": config_name(self.base_config, w, "base_config"),
            "scheme": text(self.scheme, w, "scheme", "s2r2l", SCHEMES),
            "trials": whole(self.trials, w, "trials", 30),
            "startup_trials": whole(self.startup_trials, w, "startup_trials", 8, minimum=0),
            "sampler_seed": whole(self.sampler_seed, w, "sampler_seed", 0, minimum=0),
            "train_seed": whole(self.train_seed, w, "train_seed", 1000, minimum=0),
            "validation_seeds": seeds(self.validation_seeds, w, "validation_seeds", [2001, 2002]),
            "recheck_top": whole(self.recheck_top, w, "recheck_top", 3),
            "recheck_seeds": seeds(self.recheck_seeds, w, "recheck_seeds", [1101, 1102], empty_ok=True),
            "throughput_penalty": number(self.throughput_penalty, w, "throughput_penalty", 10.0, strict=False),
            "space": frozen({path: space_entry(path, spec) for path, spec in self.space.items()}),
            "fixed": frozen(self.fixed),
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @classmethod
    def from_plan(cls, plan: Any) -> "SearchPlan":
        """The ``[search]`` of ``plan``: a :class:`~sb3_tsc.reproduce.plan.Plan`, or a plan file's tables."""
        found = plan.get("search") if isinstance(plan, Mapping) else getattr(plan, "search", None)
        if found is None:
            raise ConfigError(f"the plan has no [search] section; add one ({SEE})")
        return found if isinstance(found, cls) else from_table(cls, found, cls.TABLE)


def space_entry(path: str, spec: Any) -> tuple[Any, ...] | Mapping[str, Any]:
    """One ``[search.space]`` entry, checked: a tuple of choices, or ``{low, high, log}``."""
    check_config_path(path, "[search.space]")
    if isinstance(spec, (list, tuple)) and spec:
        if any(isinstance(c, (Mapping, list, tuple)) for c in spec):
            raise ConfigError(f"[search.space] {path}: each choice is one value; give e.g. [2, 4, 8]")
        return tuple(spec)
    if isinstance(spec, Mapping) and {"low", "high"} <= set(spec):
        unknown = sorted(set(spec) - set(RANGE_KEYS))
        if unknown:
            raise ConfigError(f"[search.space] {path}: unknown range key(s) {', '.join(unknown)}; valid: {', '.join(RANGE_KEYS)}")
        low, high, log = spec["low"], spec["high"], spec.get("log", False)
        if not all(isinstance(b, (int, float)) and not isinstance(b, bool) and math.isfinite(b) for b in (low, high)) or not low < high:
            raise ConfigError(f"[search.space] {path}: give finite bounds with low < high")
        if not isinstance(log, bool):
            raise ConfigError(f"[search.space] {path}: log = {shown(log)} is not true or false; write log = true or log = false")
        if log and low <= 0:
            raise ConfigError(f"[search.space] {path}: a log range needs low > 0")
        return frozen({"low": float(low), "high": float(high), "log": log})
    raise ConfigError(f"[search.space] {path}: give a list of choices or {{low = ..., high = ..., log = true|false}}")


def check_config_path(path: Any, where: str) -> None:
    """Refuse a dotted path that is not one setting of a training configuration."""
    node: Any = TrainConfig()
    parts = path.split(".") if isinstance(path, str) else [None]
    for part in parts:
        if not is_dataclass(node) or part not in {f.name for f in fields(node)}:
            raise ConfigError(f"{where} {path} is not a setting of a training configuration; give a dotted path such as learner.learning_rate")
        node = getattr(node, part)
    if is_dataclass(node):
        raise ConfigError(f"{where} {path} is a table of settings; give one of its settings, e.g. {path}.{fields(node)[0].name}")
