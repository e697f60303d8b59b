"""The SUMO input files of a run: the built-in grid with its demand, or a user's own files."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from sb3_tsc.errors import ScenarioError
from sb3_tsc.scenario.demand import TEST_SCHEDULE, DemandSchedule, VehicleSpec, period_pair_probabilities, write_demand
from sb3_tsc.scenario.grid import GridSpec, build_grid
from sb3_tsc.scenario.randomisation import RealityRanges
from sb3_tsc.scenario.reality import RealityConfig
from sb3_tsc.scenario.reality_files import perturb_route_files
from sb3_tsc.scenario.sumocfg import cfg_file, cfg_files, cfg_scale, sumocfg_times
from sb3_tsc.sumo_tools import check_sumo_xml


@dataclass
class SumoInputs:
    """Files and options handed to SUMO."""

    net_file: Path
    route_files: list[Path] = field(default_factory=list)
    additional_files: list[Path] = field(default_factory=list)
    sumocfg: Path | None = None
    extra_args: list[str] = field(default_factory=list)
    replaces_cfg_routes: bool = False
    """With ``sumocfg``: ``route_files`` are given to SUMO in place of the configuration's own
    (perturbed copies of them); otherwise they are the configuration's business."""

    def command_args(self) -> list[str]:
        additional = [str(p) for p in self.additional_files]
        if self.sumocfg is not None:
            args = ["-c", str(self.sumocfg)]
            if self.replaces_cfg_routes:  # an -r on the command line replaces the configuration's list
                args += ["-r", ",".join(str(p) for p in self.route_files)]
            if additional:  # an -a on the command line replaces the configuration's own list
                additional = [str(p) for p in cfg_files(self.sumocfg, "additional-files")] + additional
        else:
            args = ["-n", str(self.net_file)]
            if self.route_files:
                args += ["-r", ",".join(str(p) for p in self.route_files)]
        if additional:
            args += ["-a", ",".join(additional)]
        return args + list(self.extra_args)


@dataclass
class GridScenario:
    """The thesis grid with its random-trip demand.

    Parameters
    ----------
    spec:
        Grid geometry.
    demand:
        Demand schedule (``TRAIN_SCHEDULE``, ``TEST_SCHEDULE`` or your own).
    vehicle:
        Vehicle type.
    reality:
        Driver behaviour and demand perturbations written into the route file (None: none).
    randomise:
        Domain randomisation: each episode's reality drawn from these ranges (:meth:`for_episode`).
    """

    spec: GridSpec = field(default_factory=GridSpec)
    demand: DemandSchedule = TEST_SCHEDULE
    vehicle: VehicleSpec = field(default_factory=VehicleSpec)
    reality: RealityConfig | None = None
    randomise: RealityRanges | None = None

    def for_episode(self, seed: int) -> "GridScenario":
        """The scenario of the episode with seed ``seed``: with a reality drawn when randomised."""
        return self if self.randomise is None else replace(self, reality=self.randomise.draw(seed), randomise=None)

    def __post_init__(self) -> None:
        if self.reality is not None:
            period_pair_probabilities(self.spec, self.demand, self.reality)  # a probability above 1 fails here, not in SUMO

    def materialise(self, folder: str | Path, episode_s: float) -> SumoInputs:
        """Build the network and write the demand for an episode of ``episode_s`` seconds."""
        folder = Path(folder)
        net = build_grid(self.spec, folder)
        routes = write_demand(self.spec, self.demand, episode_s, folder / f"{self.demand.name}.rou.xml", self.vehicle, self.reality)
        # Flows give only origin and destination: a rerouting device on every vehicle routes it by
        # current travel time when it departs (thesis 5.2); no rerouting on the way.
        extra = [
            "--device.rerouting.probability", "1",
            "--device.rerouting.period", "0",
        ]
        return SumoInputs(net_file=net, route_files=[routes], extra_args=extra)

    def describe(self) -> dict:
        return {
            "kind": "grid",
            "rows": self.spec.rows,
            "cols": self.spec.cols,
            "block_m": self.spec.block_m,
            "speed_limit_kmh": self.spec.speed_limit_kmh,
            "lanes": self.spec.lanes,
            "demand": self.demand.name,
            "probabilities": list(self.demand.probabilities),
            "reading": self.demand.reading,
            "demand_scale": self.demand.scale,
            "vehicle": {
                "length_m": self.vehicle.length_m,
                "min_gap_m": self.vehicle.min_gap_m,
                "emission_class": self.vehicle.emission_class,
            },
            **_reality_description(self.reality),
            **_randomise_description(self.randomise),
        }


@dataclass
class FileScenario:
    """A user's SUMO scenario: a network plus route files, or a ``.sumocfg``.

    Parameters
    ----------
    net_file:
        ``.net.xml`` (optional when ``sumocfg`` names one).
    route_files:
        Route or trip files.
    sumocfg:
        A SUMO configuration; its network and routes are used, and its other options kept.
    reality:
        Driver behaviour and demand perturbations: perturbed copies of the route files and
        ``--scale`` (None: the files as they are). See :mod:`~sb3_tsc.scenario.reality_files`.
    randomise:
        Domain randomisation: each episode's reality drawn from these ranges (:meth:`for_episode`).
    """

    net_file: str | Path | None = None
    route_files: list[str | Path] = field(default_factory=list)
    sumocfg: str | Path | None = None
    reality: RealityConfig | None = None
    randomise: RealityRanges | None = None

    def for_episode(self, seed: int) -> "FileScenario":
        """The scenario of the episode with seed ``seed``: with a reality drawn when randomised."""
        return self if self.randomise is None else replace(self, reality=self.randomise.draw(seed), randomise=None)

    def __post_init__(self) -> None:
        if self.reality is not None:
            self.reality.check_for_files()
        if self.sumocfg is not None:
            cfg = Path(self.sumocfg)
            check_sumo_xml(cfg, ("configuration", "sumoConfiguration"), "SUMO configuration")
            sumocfg_times(cfg)  # the whole file parses and its times are usable, before SUMO is started
            if self.net_file is None:
                self.net_file = cfg_file(cfg, "net-file")
                if self.net_file is None:
                    raise ScenarioError(f"configuration '{cfg}' names no net-file; add one or pass --net")
        if self.net_file is None:
            raise ScenarioError("no network given; pass a .net.xml file or a .sumocfg")
        check_sumo_xml(Path(self.net_file), ("net",), "network file")
        for route in self.route_files:
            check_sumo_xml(Path(route), ("routes",), "route file")

    def materialise(self, folder: str | Path, episode_s: float) -> SumoInputs:
        """The user's files; with a reality, perturbed copies of the route files written into ``folder``."""
        inputs = SumoInputs(
            net_file=Path(self.net_file),
            route_files=[Path(p) for p in self.route_files],
            sumocfg=Path(self.sumocfg) if self.sumocfg else None,
        )
        if self.reality is None or self.reality.is_identity:
            return inputs
        cfg = inputs.sumocfg
        if self.reality.changes_drivers or self.reality.changes_od_weights:
            # with a configuration, SUMO loads its route files (and not --routes given beside it)
            routes = cfg_files(cfg, "route-files") if cfg is not None else inputs.route_files
            additional = cfg_files(cfg, "additional-files") if cfg is not None else []
            inputs.route_files = perturb_route_files(self.reality, routes, Path(folder), additional)
            inputs.replaces_cfg_routes = cfg is not None and bool(routes)
        if self.reality.demand_level != 1.0:
            # --scale on the command line replaces the configuration's own, so the two multiply
            own = cfg_scale(cfg) if cfg is not None else 1.0
            inputs.extra_args += ["--scale", repr(own * self.reality.demand_level)]
        return inputs

    def describe(self) -> dict:
        return {
            "kind": "files",
            "net_file": str(self.net_file),
            "route_files": [str(p) for p in self.route_files],
            "sumocfg": str(self.sumocfg) if self.sumocfg else None,
            **_reality_description(self.reality),
            **_randomise_description(self.randomise),
        }


def _randomise_description(randomise: RealityRanges | None) -> dict:
    return {} if randomise is None else {"randomise": randomise.to_dict()}


def _reality_description(reality: RealityConfig | None) -> dict:
    """``{"reality": ...}`` when it changes something (a run without one describes itself as before)."""
    return {} if reality is None or reality.is_identity else {"reality": reality.describe()}
