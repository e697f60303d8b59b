"""Which scenario a run simulates, as a plain configuration that is saved with the run."""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from sb3_tsc.errors import ConfigError, check_setting_types, reject_unknown_keys
from sb3_tsc.scenario.benchmark_maps import benchmark_map, map_sumocfg
from sb3_tsc.scenario.demand import DemandSchedule, schedule_by_name
from sb3_tsc.scenario.grid import GridSpec
from sb3_tsc.scenario.departures import last_departure_s
from sb3_tsc.scenario.inputs import FileScenario, GridScenario
from sb3_tsc.scenario.sumocfg import sumocfg_route_files, sumocfg_times
from sb3_tsc.scenario.randomisation import RealityRanges
from sb3_tsc.scenario.reality import RealityConfig


@dataclass(frozen=True)
class ScenarioConfig:
    """Which scenario a run simulates: the built-in grid with a demand, or your own SUMO files.

    Parameters
    ----------
    rows, cols:
        Built-in grid size (thesis: 4 x 4).
    demand:
        Built-in schedule of the grid: ``train`` or ``test``.
    probabilities:
        Your own schedule for the grid instead (per-second release probability of every OD
        pair, one value per period of equal length).
    reading, demand_scale:
        Read the grid's schedule another way (``per_pair`` or ``per_origin``, see
        :data:`~sb3_tsc.scenario.demand.READINGS`) or scaled (default: as the schedule says).
    net, routes, sumocfg:
        Your own network and route files, or a ``.sumocfg``, instead of the grid.
    benchmark_map:
        One of the field's benchmark maps instead (RESCO's, :data:`~sb3_tsc.scenario.benchmark_maps.RESCO_MAPS`),
        fetched at first use; saved by name, so a run folder moves between machines.
    reality:
        A stand-in for the real world: driver behaviour and demand perturbed, seeded (a
        :class:`~sb3_tsc.scenario.reality.RealityConfig` or its settings as a dict; None: none).
    randomise:
        Domain randomisation instead: each episode draws its reality from these ranges (a
        :class:`~sb3_tsc.scenario.randomisation.RealityRanges` or a dict; None: none).
    """

    rows: int = 4
    cols: int = 4
    demand: str = "test"
    probabilities: tuple[float, ...] | None = None
    reading: str | None = None
    demand_scale: float | None = None
    net: str | None = None
    routes: tuple[str, ...] = ()
    sumocfg: str | None = None
    benchmark_map: str | None = None
    reality: RealityConfig | None = None
    randomise: RealityRanges | None = None

    def __post_init__(self) -> None:
        check_setting_types(self, "scenario")
        if isinstance(self.reality, dict):
            object.__setattr__(self, "reality", RealityConfig.from_dict(self.reality))
        if isinstance(self.randomise, dict):
            object.__setattr__(self, "randomise", RealityRanges.from_dict(self.randomise))
        if self.reality is not None and self.randomise is not None:
            raise ConfigError("scenario has both reality and randomise; give one (randomise draws a reality per episode)")
        object.__setattr__(self, "routes", tuple(str(r) for r in self.routes))
        if self.benchmark_map is not None:
            benchmark_map(self.benchmark_map)  # the name is checked; the files are fetched at first use
            if self.net or self.sumocfg or self.routes:
                raise ConfigError("--map is a whole scenario; drop --net/--routes/--sumocfg or --map")
        if self.probabilities is not None:
            if not all(isinstance(p, numbers.Real) and not isinstance(p, bool) and math.isfinite(p) for p in self.probabilities):
                raise ConfigError(f"scenario setting probabilities={list(self.probabilities)!r} holds a value that is not a number; give probabilities in [0, 1]")
            object.__setattr__(self, "probabilities", tuple(float(p) for p in self.probabilities))
        if self.routes and not (self.net or self.sumocfg):
            raise ConfigError("--routes needs --net; give the network the routes belong to")
        grid_only = [name for name in ("probabilities", "reading", "demand_scale") if getattr(self, name) is not None]
        if self.uses_files and grid_only:
            raise ConfigError(f"{', '.join('--' + n.replace('_', '-') for n in grid_only)} apply to the built-in grid, not to --net/--sumocfg; drop them")
        if self.reality is not None:
            if self.uses_files:
                self.reality.check_for_files()
            else:
                self.build()  # the grid's probabilities with the reality applied must stay <= 1

    @property
    def uses_files(self) -> bool:
        return bool(self.net or self.sumocfg or self.benchmark_map)

    @property
    def sumocfg_file(self) -> str | None:
        """The ``.sumocfg`` simulated: the one given, or the benchmark map's (fetched now)."""
        return str(map_sumocfg(self.benchmark_map)) if self.benchmark_map else self.sumocfg

    def horizon(self) -> tuple[float, str] | None:
        """The episode length the scenario's own files give, with where it comes from: the
        ``.sumocfg``'s begin to end, else the route files' last departure (None: the built-in grid,
        or files that give no time).
        """
        if not self.uses_files:
            return None
        begin, sumocfg = 0.0, self.sumocfg_file
        if sumocfg:
            begin, end = sumocfg_times(sumocfg)
            if end is not None:
                return end - begin, "the .sumocfg's begin to end"
        routes = [*self.routes, *(sumocfg_route_files(sumocfg) if sumocfg else [])]
        last = last_departure_s(routes)
        if last is None or last <= begin:
            return None
        return last - begin, "until the routes' last departure"

    def build(self) -> GridScenario | FileScenario:
        """The scenario object (files are checked here)."""
        if self.uses_files:
            return FileScenario(net_file=self.net, route_files=list(self.routes), sumocfg=self.sumocfg_file, reality=self.reality, randomise=self.randomise)
        demand = DemandSchedule("custom", self.probabilities) if self.probabilities else schedule_by_name(self.demand)
        changes = {k: v for k, v in (("reading", self.reading), ("scale", self.demand_scale)) if v is not None}
        if changes:
            demand = replace(demand, **changes)
        return GridScenario(spec=GridSpec(rows=self.rows, cols=self.cols), demand=demand, reality=self.reality, randomise=self.randomise)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["routes"] = list(self.routes)
        d["probabilities"] = list(self.probabilities) if self.probabilities is not None else None
        for name in ("reality", "randomise"):
            if getattr(self, name) is None:
                del d[name]  # a run without one saves the configuration it always saved
            else:
                d[name] = getattr(self, name).to_dict()
        if self.benchmark_map is None:
            del d["benchmark_map"]
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "ScenarioConfig":
        reject_unknown_keys({f.name for f in fields(cls)}, data, "scenario")
        return cls(**data)
