"""The experiment plan (``experiments/configs/reproduce.toml``) as one typed, checked object.

:func:`load_plan` reads the file once and builds a :class:`Plan`: its scales, how every run
reads the grid's demand (``[scenario]``), and one table per experiment. Every key and value is
checked as the training configurations are (an unknown key, a quoted number, a negative seed,
an unknown controller are refused in one line), so a bad plan stops before any run starts.

Test seeds are kept apart: a scale's ``test_seeds`` may not be a seed the plan uses for anything
else (a training, a training's validation, the search, the calibration, the benchmark maps), so
no choice is ever made on a test episode.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError, reject_unknown_keys
from sb3_tsc.reproduce.checks import SEE, entries, from_table, frozen, number, shown, text
from sb3_tsc.reproduce.resco_plan import RescoPlan, RescoSearchPlan
from sb3_tsc.reproduce.search_plan import SearchPlan
from sb3_tsc.reproduce.sim2real_plan import Sim2RealPlan
from sb3_tsc.reproduce.sections import (
    CalibrationPlan,
    FullscalePlan,
    NetworksPlan,
    SensitivityPlan,
    TestingPlan,
    TrainingPlan,
    TsnePlan,
    WeightsPlan,
)
from sb3_tsc.reproduce.specs import Scale, fresh_seeds, validation_seed
from sb3_tsc.scenario import TEST_SCHEDULE
from sb3_tsc.scenario.demand import READINGS

SCENARIO_FILES = ("net", "routes", "sumocfg")


@dataclass(frozen=True)
class ScenarioPlan:
    """``[scenario]``: what every run of the plan simulates.

    Parameters
    ----------
    reading, demand_scale:
        How the grid's schedules are read (default: the calibrated reading of the test schedule).
    net, routes, sumocfg:
        Your own files instead of the grid, which every run then trains and tests on.
    """

    reading: str | None = None
    demand_scale: float | None = None
    net: str | None = None
    routes: tuple[str, ...] = ()
    sumocfg: str | None = None

    def __post_init__(self) -> None:
        w = "[scenario]"
        for key, example in (("net", "my.net.xml"), ("sumocfg", "my.sumocfg")):
            value = getattr(self, key)
            if value is None:
                continue
            value = str(value) if isinstance(value, Path) else value
            if not isinstance(value, str) or not value.strip():
                raise ConfigError(f'{w} {key} = {shown(value)} is not a file name; write e.g. {key} = "{example}"')
            object.__setattr__(self, key, value)
        routes = entries(self.routes, w, "routes", ["my.rou.xml"], lambda v: None if isinstance(v, (str, Path)) and str(v) else "is not a file name")
        object.__setattr__(self, "routes", tuple(str(r) for r in routes))
        if self.routes and not (self.net or self.sumocfg):
            raise ConfigError("[scenario] routes need a network; add net = ... (the network the routes belong to)")
        if self.reading is not None:
            text(self.reading, w, "reading", TEST_SCHEDULE.reading, READINGS)
        if self.demand_scale is not None:
            object.__setattr__(self, "demand_scale", number(self.demand_scale, w, "demand_scale", TEST_SCHEDULE.scale))
        grid_only = [k for k in ("reading", "demand_scale") if getattr(self, k) is not None]
        if self.uses_files and grid_only:
            raise ConfigError(f"[scenario] {' and '.join(grid_only)} {'apply' if len(grid_only) > 1 else 'applies'} to the built-in grid, not to your own files; drop {'them' if len(grid_only) > 1 else 'it'}")

    @property
    def uses_files(self) -> bool:
        return bool(self.net or self.sumocfg)

    def demand(self) -> dict[str, Any]:
        """What every run simulates, as part of its parameters (so a run made on another scenario
        is never taken for a finished one): your files (under ``"files"``), or the grid's reading."""
        if self.uses_files:
            files: dict[str, Any] = {k: getattr(self, k) for k in ("net", "sumocfg") if getattr(self, k)}
            if self.routes:
                files["routes"] = list(self.routes)
            return {"files": {k: files[k] for k in SCENARIO_FILES if k in files}}
        reading = self.reading if self.reading is not None else TEST_SCHEDULE.reading
        scale = self.demand_scale if self.demand_scale is not None else TEST_SCHEDULE.scale
        return {"reading": reading, "demand_scale": float(scale)}


SECTIONS: dict[str, type] = {
    "calibration": CalibrationPlan,
    "weights": WeightsPlan,
    "training": TrainingPlan,
    "testing": TestingPlan,
    "fullscale": FullscalePlan,
    "sensitivity": SensitivityPlan,
    "tsne": TsnePlan,
    "networks": NetworksPlan,
    "sim2real": Sim2RealPlan,
    "search": SearchPlan,
    "resco": RescoPlan,
    "resco-search": RescoSearchPlan,
}
"""Each experiment's table of the plan (absent tables are None: their experiments cannot run)."""


@dataclass(frozen=True, kw_only=True)
class Plan:
    """An experiment plan, checked.

    Parameters
    ----------
    scales:
        Scale name -> :class:`Scale` (``--scale``).
    scenario:
        What every run simulates.
    calibration, weights, training, testing, fullscale, sensitivity, tsne, networks, sim2real, search, resco, resco_search:
        Each experiment's table (``resco_search``: ``[resco-search]``), or None when the plan has none.
    """

    scales: Mapping[str, Scale]
    scenario: ScenarioPlan = field(default_factory=ScenarioPlan)
    calibration: CalibrationPlan | None = None
    weights: WeightsPlan | None = None
    training: TrainingPlan | None = None
    testing: TestingPlan | None = None
    fullscale: FullscalePlan | None = None
    sensitivity: SensitivityPlan | None = None
    tsne: TsnePlan | None = None
    networks: NetworksPlan | None = None
    sim2real: Sim2RealPlan | None = None
    search: SearchPlan | None = None
    resco: RescoPlan | None = None
    resco_search: RescoSearchPlan | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.scales, Mapping) or not self.scales:
            raise ConfigError(f"the plan has no scales; add a [scales.<name>] table per scale ({SEE})")
        for name, scale in self.scales.items():
            if not isinstance(scale, Scale) or scale.name != name:
                raise ConfigError(f"[scales.{name}] is not a scale named '{name}'; write it as a [scales.{name}] table")
        object.__setattr__(self, "scales", frozen(self.scales))
        for where, key, value in self._per_scale_settings():
            unknown = sorted(set(value) - set(self.scales)) if isinstance(value, Mapping) else []
            if unknown:
                raise ConfigError(f"{where} {key} names scale(s) {', '.join(unknown)} the plan does not have; use {', '.join(self.scales)}")
        used = seeds_in_use(self)
        for scale in self.scales.values():
            check_test_seeds(scale, used)

    def _per_scale_settings(self) -> list[tuple[str, str, Any]]:
        found = []
        if self.calibration is not None:
            found.append(("[calibration]", "episode_s", self.calibration.episode_s))
        if self.sim2real is not None:
            found += [("[sim2real]", "train_episodes", self.sim2real.train_episodes), ("[sim2real]", "real_episode_s", self.sim2real.real_episode_s)]
        if self.resco is not None:
            found += [("[resco]", key, value) for key, value in self.resco.per_scale_settings()]
        if self.resco_search is not None:
            found += [("[resco-search]", key, value) for key, value in self.resco_search.per_scale_settings()]
        return found

    def scale(self, name: str) -> Scale:
        """The scale called ``name``."""
        if name not in self.scales:
            raise ConfigError(f"unknown scale '{name}'; choose one of {', '.join(self.scales)} (the [scales] of the plan)")
        return self.scales[name]

    def section(self, name: str) -> Any:
        """The table of experiment ``name``; a plan without it cannot run the experiment."""
        sec = getattr(self, name.replace("-", "_"), None) if name in SECTIONS else None
        if sec is None:
            raise ConfigError(f"the plan has no [{name}] section; add one ({SEE}) or run other experiments")
        return sec

    def on_files(self, net: str | None = None, routes: tuple[str, ...] = (), sumocfg: str | None = None) -> "Plan":
        """The same plan with every run on your own files instead of the built-in grid."""
        return replace(self, scenario=ScenarioPlan(net=net, routes=tuple(routes), sumocfg=sumocfg))

    def at_demand(self, reading: str | None = None, demand_scale: float | None = None) -> "Plan":
        """The same plan with the grid's schedules read otherwise (``None`` keeps the plan's value).

        Parameters
        ----------
        reading:
            ``per_pair`` or ``per_origin``.
        demand_scale:
            The factor on the schedules (e.g. the calibration's light level).
        """
        if reading is None and demand_scale is None:
            return self
        if self.scenario.uses_files:
            raise ConfigError("a demand reading or scale applies to the built-in grid, not to your own files; drop it, or drop --net/--sumocfg")
        reading = reading if reading is not None else self.scenario.reading
        demand_scale = demand_scale if demand_scale is not None else self.scenario.demand_scale
        return replace(self, scenario=ScenarioPlan(reading=reading, demand_scale=demand_scale))


def seeds_in_use(plan: Plan) -> dict[int, str]:
    """Every seed ``plan`` uses for something other than a test episode -> what it is (the first use named).

    Parameters
    ----------
    plan:
        The plan: its scales' training seeds (and their validation seeds), the search's, the
        calibration's and the benchmark maps' seeds.
    """
    used: dict[int, str] = {}

    def training(seed: int, owner: str) -> None:
        used.setdefault(seed, f"a training seed of {owner}")
        used.setdefault(validation_seed(seed), f"the validation seed of training seed {seed} of {owner}")

    def others(found: Any, what: str) -> None:
        for seed in found:
            used.setdefault(seed, what)

    for scale in plan.scales.values():
        for seed in scale.seeds:
            training(seed, f"[scales.{scale.name}]")
    if plan.search is not None:  # its trials validate on validation_seeds only (validation_every = 0)
        others(plan.search.validation_seeds, "a validation seed of [search]")
        others(plan.search.recheck_seeds, "a recheck seed of [search]")
        others((plan.search.train_seed + k for k in range(plan.search.trials)), "the training seed of a [search] trial")
    if plan.calibration is not None:
        others(plan.calibration.seeds, "a seed of [calibration]")
    if plan.resco is not None:
        others(plan.resco.test_seeds, "a test seed of [resco]")
        for seed in plan.resco.train_seeds:
            training(seed, "[resco]")
    if plan.resco_search is not None:
        training(plan.resco_search.train_seed, "[resco-search]")
    return used


def check_test_seeds(scale: Scale, used: Mapping[int, str]) -> None:
    """Refuse test seeds of ``scale`` that are fewer than its training seeds or in ``used``.

    Parameters
    ----------
    scale:
        The scale whose ``test_seeds`` are checked.
    used:
        Seed -> what it is, of :func:`seeds_in_use`.
    """
    if not scale.test_seeds:
        return  # a scale built in code without test seeds: its sections that test refuse it
    where, listed = f"[scales.{scale.name}]", shown(list(scale.test_seeds))
    scale.pairs()  # one test seed per training seed
    for seed in scale.test_seeds:
        if seed in used:
            taken = set(used) | set(scale.test_seeds)
            fixed = [fresh_seeds(1, taken, max(scale.test_seeds) + 1)[0] if s == seed else s for s in scale.test_seeds]
            raise ConfigError(
                f"{where} test_seeds = {listed}: {seed} is {used[seed]}; test on seeds no other part of the plan uses, "
                f"e.g. test_seeds = {shown(fixed)}"
            )


def plan_from_dict(data: Mapping[str, Any]) -> Plan:
    """A :class:`Plan` from the tables of a plan file (unknown tables and keys are refused)."""
    reject_unknown_keys(["scales", "scenario", *SECTIONS], data, "plan")
    scales = data.get("scales")
    if not isinstance(scales, Mapping):
        raise ConfigError(f"scales = {shown(scales)} is not a table of scales; write one [scales.<name>] table per scale ({SEE})")
    for name, table in scales.items():  # a plan file names its test seeds; only a scale built in code may lack them
        if isinstance(table, Mapping) and table.get("test_seeds", []) == []:
            missing = "test_seeds = [] is empty" if "test_seeds" in table else "has no test_seeds"
            raise ConfigError(f"[scales.{name}] {missing}; give one SUMO seed per training seed that no other part of the plan uses, e.g. test_seeds = [7001, 7002, 7003]")
    built = {name: from_table(Scale, table, f"[scales.{name}]", name=name) for name, table in scales.items()}
    sections = {name.replace("-", "_"): from_table(cls, data[name], f"[{name}]") for name, cls in SECTIONS.items() if name in data}
    scenario = from_table(ScenarioPlan, data.get("scenario", {}), "[scenario]")
    return Plan(scales=built, scenario=scenario, **sections)


def load_plan(path: str | Path) -> Plan:
    """Read and check the experiment plan at ``path``."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"experiment plan '{path}' does not exist; give --plan a plan file such as experiments/configs/reproduce.toml")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"experiment plan '{path}' is not valid TOML ({exc})") from None
    try:
        return plan_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"experiment plan '{path}': {exc}") from None


def scale_from_plan(plan: Plan, name: str) -> Scale:
    """The scale called ``name`` of ``plan`` (one line naming the known scales if it has none)."""
    return plan.scale(name)
