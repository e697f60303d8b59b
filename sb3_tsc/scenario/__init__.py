"""Scenarios: the SUMO input files of a run (network, demand, extra options).

``GridScenario`` builds the thesis grid and its demand into a folder; ``FileScenario`` wraps a
user's own network and route files or ``.sumocfg``; ``ScenarioConfig`` names either one in a
run's saved configuration; ``RealityConfig`` perturbs either one into a stand-in for the real world.
"""

from sb3_tsc.scenario.config import ScenarioConfig
from sb3_tsc.scenario.demand import (
    TEST_LITERAL,
    TEST_SCHEDULE,
    TRAIN_LITERAL,
    TRAIN_SCHEDULE,
    DemandSchedule,
    VehicleSpec,
    permitted_od_pairs,
    schedule_by_name,
    write_demand,
)
from sb3_tsc.scenario.grid import GridSpec, build_grid
from sb3_tsc.scenario.inputs import FileScenario, GridScenario, SumoInputs
from sb3_tsc.scenario.reality import TIME_PROFILES, RealityConfig

__all__ = [
    "SumoInputs",
    "GridScenario",
    "FileScenario",
    "ScenarioConfig",
    "RealityConfig",
    "TIME_PROFILES",
    "GridSpec",
    "DemandSchedule",
    "VehicleSpec",
    "TRAIN_SCHEDULE",
    "TEST_SCHEDULE",
    "TRAIN_LITERAL",
    "TEST_LITERAL",
    "permitted_od_pairs",
    "schedule_by_name",
    "build_grid",
    "write_demand",
]
