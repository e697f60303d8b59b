"""The experiments' tables of the plan (``[weights]``, ``[testing]``, ...), each a frozen dataclass
that checks itself when built, so a bad value is refused before any run starts.

Lists become tuples and tables read-only mappings; numbers become floats where the runs'
parameters hold floats, so a plan written with ``30`` or ``30.0`` makes the same runs.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from sb3_tsc.controllers import CONTROLLERS
from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.checks import (
    at_scale,
    entries,
    from_table,
    frozen,
    names,
    number,
    numbers_list,
    per_scale,
    seed_choice,
    seeds,
    set_fields,
    shown,
    text,
)
from sb3_tsc.reproduce.specs import Scale
from sb3_tsc.scenario.demand import READINGS
from sb3_tsc.wrappers import SCHEMES

CONTROLLER_NAMES = tuple(CONTROLLERS)
FOLDER_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")  # names that become folders of the results tree


def configs(value: Any, where: str, key: str = "configs") -> tuple[str, ...]:
    """Names of training configurations (files of the configs folder, without ``.toml``)."""

    def problem(v: Any) -> str | None:
        return None if isinstance(v, str) and FOLDER_NAME.fullmatch(v) else "is not the name of a configuration file"

    return entries(value, where, key, ["tuned"], problem)


def config_name(value: Any, where: str, key: str) -> str:
    """One training configuration's name."""
    if not (isinstance(value, str) and FOLDER_NAME.fullmatch(value)):
        raise ConfigError(f'{where} {key} = {shown(value)} is not the name of a configuration file; write e.g. {key} = "tuned" (experiments/configs/tuned.toml)')
    return value


def controllers(value: Any, where: str) -> tuple[str, ...]:
    return names(value, where, "controllers", "controller", CONTROLLER_NAMES, ["max-pressure", "fixed-time"])


def schemes(value: Any, where: str) -> tuple[str, ...]:
    return names(value, where, "schemes", "scheme", SCHEMES, list(SCHEMES))


@dataclass(frozen=True, kw_only=True)
class Section:
    """What every experiment's table has.

    Parameters
    ----------
    seeds:
        ``all`` of the scale's seeds, or its ``first`` only (and, where it tests, the test
        seed paired with each: the first test seed with the first training seed).
    """

    TABLE: ClassVar[str] = "[experiment]"
    seeds: str = "all"

    def __post_init__(self) -> None:
        seed_choice(self.seeds, self.TABLE)

    def seeds_of(self, scale: Scale) -> tuple[int, ...]:
        """The training seeds of ``scale`` this experiment runs."""
        return scale.seeds[:1] if self.seeds == "first" else scale.seeds

    def pairs_of(self, scale: Scale) -> tuple[tuple[int, int], ...]:
        """(training seed, test seed) of every training seed of ``scale`` this experiment runs."""
        return scale.pairs(first=self.seeds == "first")

    def test_seeds_of(self, scale: Scale) -> tuple[int, ...]:
        """The test seeds of ``scale`` this experiment's test episodes run on."""
        return tuple(test for _train, test in self.pairs_of(scale))


CALIBRATION_SEEDS = (2001, 2002)
"""The calibration's seeds by default: the search's train-demand validation seeds."""


@dataclass(frozen=True, kw_only=True)
class CalibrationPlan:
    """``[calibration]``: Max Pressure on the train schedule read several ways, on validation seeds.

    Parameters
    ----------
    readings:
        Reading (``per_pair``, ``per_origin``) -> the scale factors tried with it.
    episode_s:
        Episode length, one for all scales or a table by scale (default: the scale's ``eval_episode_s``).
    seeds:
        The SUMO seeds of the episodes (train demand; never test seeds).
    """

    TABLE: ClassVar[str] = "[calibration]"
    readings: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    episode_s: float | Mapping[str, float] = field(default_factory=dict)
    seeds: tuple[int, ...] = CALIBRATION_SEEDS

    def __post_init__(self) -> None:
        if not isinstance(self.readings, Mapping):
            raise ConfigError(f"[calibration] readings = {shown(self.readings)} is not a table; write e.g. readings = {{ per_origin = [1.0, 2.0] }}")
        for reading in self.readings:
            text(reading, "[calibration]", "readings", "per_origin", READINGS)
        factors = {r: numbers_list(f, "[calibration]", f"readings.{r}", [1.0, 2.0]) for r, f in self.readings.items()}
        set_fields(
            self,
            readings=frozen(factors),
            episode_s=per_scale(self.episode_s, self.TABLE, "episode_s", lambda v, w, k: number(v, w, k, 20000.0)),
            seeds=seeds(self.seeds, self.TABLE, "seeds", list(CALIBRATION_SEEDS)),
        )

    def episode_s_at(self, scale: Scale) -> float:
        """Episode length of the calibration runs at ``scale``."""
        return float(at_scale(self.episode_s, scale.name, self.TABLE, "episode_s", scale.eval_episode_s))

    def describe(self, scale: Scale) -> str:
        """The calibration at ``scale`` in words (its own seeds and demand, not the scale's)."""
        settings = "; ".join(f"{r} x{', x'.join(f'{f:g}' for f in fs)}" for r, fs in self.readings.items())
        return (
            f"scale '{scale.name}': Max Pressure, episodes of {self.episode_s_at(scale):g} s of the train schedule on validation seeds "
            f"[{', '.join(map(str, self.seeds))}], readings {settings}"
        )


@dataclass(frozen=True, kw_only=True)
class WeightsPlan(Section):
    """``[weights]``: S2R2L trained and tested with each self weight n, beside ``controllers``."""

    TABLE: ClassVar[str] = "[weights]"
    self_weights: tuple[float, ...]
    configs: tuple[str, ...]
    controllers: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        w = numbers_list(self.self_weights, self.TABLE, "self_weights", [0.0, 2.0], minimum=0.0, strict=False)
        set_fields(self, self_weights=w, configs=configs(self.configs, self.TABLE), controllers=controllers(self.controllers, self.TABLE))


@dataclass(frozen=True, kw_only=True)
class SchemesPlan(Section):
    """The schemes of ``configs`` trained (and, for ``[testing]``, tested) beside ``controllers``."""

    schemes: tuple[str, ...]
    configs: tuple[str, ...]
    controllers: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        set_fields(self, schemes=schemes(self.schemes, self.TABLE), configs=configs(self.configs, self.TABLE), controllers=controllers(self.controllers, self.TABLE))


class TrainingPlan(SchemesPlan):
    TABLE: ClassVar[str] = "[training]"


class TestingPlan(SchemesPlan):
    TABLE: ClassVar[str] = "[testing]"


class FullscalePlan(SchemesPlan):
    TABLE: ClassVar[str] = "[fullscale]"


@dataclass(frozen=True, kw_only=True)
class SensitivityPlan(Section):
    """``[sensitivity]``: trained S2R2L and ``controllers`` with each maximum green."""

    TABLE: ClassVar[str] = "[sensitivity]"
    max_green_s: tuple[float, ...]
    configs: tuple[str, ...]
    controllers: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        greens = numbers_list(self.max_green_s, self.TABLE, "max_green_s", [30.0, 60.0])
        set_fields(self, max_green_s=greens, configs=configs(self.configs, self.TABLE), controllers=controllers(self.controllers, self.TABLE))


@dataclass(frozen=True, kw_only=True)
class TsnePlan(Section):
    """``[tsne]``: the first-layer activations of the trained S2R2L agents of ``configs``."""

    TABLE: ClassVar[str] = "[tsne]"
    configs: tuple[str, ...]

    def __post_init__(self) -> None:
        super().__post_init__()
        set_fields(self, configs=configs(self.configs, self.TABLE))


@dataclass(frozen=True, kw_only=True)
class NetPlan:
    """``[networks.nets.<name>]``: a network made with netgenerate, and random trips on it.

    Parameters
    ----------
    name:
        The network's folder under ``networks/``.
    netgenerate:
        netgenerate's options.
    trip_period_s:
        randomTrips.py's period: one trip every this many seconds.
    """

    name: str
    netgenerate: tuple[str, ...]
    trip_period_s: float

    def __post_init__(self) -> None:
        where = f"[networks.nets.{self.name}]"
        if not (isinstance(self.name, str) and FOLDER_NAME.fullmatch(self.name)):
            raise ConfigError(f"[networks.nets] {shown(self.name)} cannot name a folder; use letters, digits, '-', '_' and '.'")
        options = entries(self.netgenerate, where, "netgenerate", ["--grid"], lambda v: None if isinstance(v, str) else "is not text", empty_ok=False)
        set_fields(self, netgenerate=options, trip_period_s=number(self.trip_period_s, where, "trip_period_s", 1.0))


@dataclass(frozen=True, kw_only=True)
class NetworksPlan(Section):
    """``[networks]``: every controller on networks made with SUMO's tools, ``seconds`` each."""

    TABLE: ClassVar[str] = "[networks]"
    seconds: float = 3600.0
    controllers: tuple[str, ...] = ()
    nets: Mapping[str, NetPlan] = field(default_factory=dict)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.nets, Mapping):
            raise ConfigError(f"[networks] nets = {shown(self.nets)} is not a table; write one [networks.nets.<name>] table per network")
        nets = {k: v if isinstance(v, NetPlan) else from_table(NetPlan, v, f"[networks.nets.{k}]", name=k) for k, v in self.nets.items()}
        set_fields(self, seconds=number(self.seconds, self.TABLE, "seconds", 3600.0), controllers=controllers(self.controllers, self.TABLE), nets=frozen(nets))
