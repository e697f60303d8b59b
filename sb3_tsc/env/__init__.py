"""The simulation side: SUMO process, signal rules, sensing and the PettingZoo environment."""

from sb3_tsc.env.config import EnvConfig
from sb3_tsc.env.env import TrafficSignalEnv
from sb3_tsc.env.sensing import SensingNoise
from sb3_tsc.env.signals import SignalTiming, StageTimer, transition_states
from sb3_tsc.env.topology import TrafficLightSpec, read_traffic_lights

__all__ = [
    "EnvConfig",
    "TrafficSignalEnv",
    "SensingNoise",
    "SignalTiming",
    "StageTimer",
    "transition_states",
    "TrafficLightSpec",
    "read_traffic_lights",
]
