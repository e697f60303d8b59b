"""Rule-based controllers: Max Pressure (on edges, the thesis's; on lanes), greedy by the largest wave,
fixed time, random, and the network's own programs run by SUMO.

A controller reads the environment's public state (queues, turning proportions, stage timers)
and returns one stage request per agent; the environment applies the same min/max green and
yellow rules to every controller.
"""

from sb3_tsc.controllers.base import Controller
from sb3_tsc.controllers.fixed_time import FixedTime
from sb3_tsc.controllers.max_pressure import LaneMaxPressure, MaxPressure
from sb3_tsc.controllers.max_wave import MaxWave
from sb3_tsc.controllers.random_stage import RandomStage
from sb3_tsc.controllers.sumo_program import SumoProgram
from sb3_tsc.errors import ConfigError

CONTROLLERS = {
    "max-pressure": MaxPressure,
    "max-pressure-lane": LaneMaxPressure,
    "max-wave": MaxWave,
    "fixed-time": FixedTime,
    "random": RandomStage,
    "sumo-static": lambda: SumoProgram("static"),
    "sumo-actuated": lambda: SumoProgram("actuated"),
    "sumo-delay": lambda: SumoProgram("delay"),
}


WARMUP_CONTROLLERS = ("max-pressure", "max-pressure-lane", "max-wave", "fixed-time", "sumo-static")
"""The controllers that may run an episode's warm-up (``EnvConfig.warmup_controller``)."""


def check_warmup_controller(name: str) -> None:
    """Refuse, in one line, a warm-up controller that is not one of :data:`WARMUP_CONTROLLERS`."""
    if name not in WARMUP_CONTROLLERS:
        raise ConfigError(f"unknown warm-up controller '{name}'; choose one of {', '.join(WARMUP_CONTROLLERS)} (--warmup-controller)")


def make_controller(name: str, **kwargs) -> Controller:
    """Build a controller by its CLI name."""
    try:
        cls = CONTROLLERS[name]
    except KeyError:
        raise ConfigError(f"unknown controller '{name}'; choose one of {', '.join(CONTROLLERS)}") from None
    return cls(**kwargs)


__all__ = ["Controller", "MaxPressure", "LaneMaxPressure", "MaxWave", "FixedTime", "RandomStage", "SumoProgram", "CONTROLLERS", "WARMUP_CONTROLLERS", "check_warmup_controller", "make_controller"]
