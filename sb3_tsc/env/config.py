"""Settings of the traffic-signal environment, validated once when created."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from sb3_tsc.env.actions import action_set_name
from sb3_tsc.env.observations import check_observation
from sb3_tsc.env.rewards import check_reward
from sb3_tsc.env.sensing import SensingNoise
from sb3_tsc.env.signals import SignalTiming
from sb3_tsc.errors import ConfigError, check_setting_types, reject_unknown_keys


MDP_DEFAULTS = {"observation": "thesis", "reward": "thesis", "actions": "stages"}
TRAINING_FUEL_INTERVAL_S = 60.0
"""Episodes without SUMO's trip output (training) read the network's fuel rate once per this many
simulated seconds (NaN in the steps between), as it is only logged; recorded episodes at every step."""


@dataclass(frozen=True)
class EnvConfig:
    """Everything that shapes an episode of :class:`~sb3_tsc.env.TrafficSignalEnv`.

    Parameters
    ----------
    timing:
        Control step, yellow/all-red, minimum and maximum green (thesis: 5, 3, 10, 60 s).
    episode_s:
        Simulated seconds per episode, warm-up included (thesis: 20000).
    warmup_s:
        Seconds at the start of each episode under the warm-up controller, before agents act and
        before metrics are recorded (thesis: 300).
    warmup_controller:
        Who runs the warm-up, by controller name: ``max-pressure`` (default, the thesis's),
        ``max-pressure-lane``, ``max-wave``, ``fixed-time`` or ``sumo-static`` (the network's own
        program; the command line's default on your own files).
    detection_range_m:
        Sensing distance upstream of the stop line (thesis: 150). Where an approach is shorter,
        the zone continues upstream across unsignalised junctions into the lanes feeding it (a
        signalised junction or the network's edge ends it; on the thesis grid the lanes end at
        lights or entrances, so nothing changes there).
    vehicle_footprint_m:
        Length plus standstill gap used to turn counts into occupancy and queue ratios
        (thesis: 5 + 2 = 7 m).
    max_depart_delay_s:
        ``None`` (default, SUMO's own): every vehicle waits to enter for as long as it takes, and
        the trip delay charges it that wait. A number drops a vehicle that cannot enter within
        this many seconds of its departure time (SUMO's ``--max-depart-delay``), which bounds the
        insertion backlog and so the simulation cost; a dropped vehicle is still charged its wait
        up to the episode's end, so dropping never makes a controller look better.
    time_to_teleport_s:
        SUMO's jam teleport time; ``-1`` (default) disables teleports so that no vehicle skips a
        queue. Teleports are counted either way.
    fuel_density_g_per_l:
        Converts SUMO's fuel output (mg/s) to ml/s. 745 g/l is a typical petrol density,
        matching the default petrol emission class.
    backend:
        ``"libsumo"`` or ``"traci"``.
    gui:
        Watch the run in ``sumo-gui`` (forces TraCI).
    seed:
        Seed of the first episode; each later reset without a seed draws a new one from it.
    program_id:
        Traffic-light program whose green phases are the stages (default: each light's first).
    clearance_from_program:
        Each light's yellow and all-red between stages are those of its program (its longest
        yellow phase, and the all-red phases after one) where the program has a yellow phase;
        ``timing.yellow_s``/``all_red_s`` apply where it has none, and everywhere when False.
        The thesis grid's program has 3 s yellow, the thesis's.
    sumo_args:
        Extra SUMO command-line options.
    observation, reward, actions:
        The MDP's parts by name (:mod:`~sb3_tsc.env.observations`, :mod:`~sb3_tsc.env.rewards`,
        :mod:`~sb3_tsc.env.actions`); the thesis's by default.
    sensing:
        Imperfect detectors: missed vehicles and count noise in what the env reads from the
        sensed lanes (observations, rewards, the queues and turning counts controllers read),
        never in the network-wide truth or the metrics (a
        :class:`~sb3_tsc.env.sensing.SensingNoise` or its settings as a dict; None: perfect).
    """

    timing: SignalTiming = field(default_factory=SignalTiming)
    episode_s: float = 20000.0
    warmup_s: float = 300.0
    warmup_controller: str = "max-pressure"
    detection_range_m: float = 150.0
    vehicle_footprint_m: float = 7.0
    max_depart_delay_s: float | None = None
    time_to_teleport_s: float = -1.0
    fuel_density_g_per_l: float = 745.0
    backend: str = "libsumo"
    gui: bool = False
    seed: int = 0
    program_id: str | None = None
    clearance_from_program: bool = True
    sumo_args: tuple[str, ...] = ()
    sensing: SensingNoise | None = None
    observation: str = "thesis"
    reward: str = "thesis"
    actions: str = "stages"

    def __post_init__(self) -> None:
        check_setting_types(self, "env")
        if isinstance(self.sensing, dict):
            object.__setattr__(self, "sensing", SensingNoise.from_dict(self.sensing))
        if self.sensing is not None and not isinstance(self.sensing, SensingNoise):
            raise ConfigError(f"env setting sensing={self.sensing!r} is not a table of settings; write [sensing] with miss_rate, count_noise_sd and seed, or leave it out")
        if self.episode_s <= 0:
            raise ConfigError(f"episode_s={self.episode_s} is not positive; give a duration > 0 s")
        if not 0 <= self.seed < 2**32:
            raise ConfigError(f"seed={self.seed} is outside 0..{2**32 - 1}; give a non-negative seed")
        if self.warmup_s < 0:
            raise ConfigError(f"warmup_s={self.warmup_s} is negative; give 0 or more seconds")
        if self.warmup_s + self.timing.control_step_s > self.episode_s:
            raise ConfigError(
                f"episode_s={self.episode_s} leaves no control step after the {self.warmup_s} s warm-up; "
                "lengthen the episode or shorten the warm-up"
            )
        if self.detection_range_m <= 0 or self.vehicle_footprint_m <= 0:
            raise ConfigError("detection_range_m and vehicle_footprint_m must be positive")
        if self.max_depart_delay_s is not None and self.max_depart_delay_s < 0:
            raise ConfigError(f"max_depart_delay_s={self.max_depart_delay_s} is negative; give seconds >= 0 or None")
        if self.fuel_density_g_per_l <= 0:
            raise ConfigError("fuel_density_g_per_l must be positive")
        check_observation(self.observation)
        check_reward(self.reward)
        object.__setattr__(self, "actions", action_set_name(self.actions))
        if self.gui and self.backend == "libsumo":
            object.__setattr__(self, "backend", "traci")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["sumo_args"] = list(self.sumo_args)
        if self.sensing is None:
            del d["sensing"]  # a run with perfect detectors saves the configuration it always saved
        else:
            d["sensing"] = self.sensing.to_dict()
        for name, default in MDP_DEFAULTS.items():
            if d[name] == default:  # a run with the thesis's MDP saves the configuration it always saved
                del d[name]
        if self.warmup_controller == "max-pressure":
            del d["warmup_controller"]  # the default: configurations saved before stay the same
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "EnvConfig":
        data = dict(data)
        reject_unknown_keys(cls.__dataclass_fields__, data, "env")
        timing = data.pop("timing", {})
        if isinstance(timing, dict):
            reject_unknown_keys(SignalTiming.__dataclass_fields__, timing, "timing")
            timing = SignalTiming(**timing)
        if isinstance(data.get("sumo_args"), list):  # anything else is refused in __post_init__
            data["sumo_args"] = tuple(data["sumo_args"])
        return cls(timing=timing, **data)


def check_arguments(scenario: Any, config: EnvConfig, warmup_controller: Any, render_mode: str | None) -> None:
    """One-line errors for an env that could not run as asked."""
    if scenario is None:
        raise ConfigError("no scenario given; pass a GridScenario or FileScenario from sb3_tsc.scenario")
    if warmup_controller is None and config.warmup_s > 0:
        raise ConfigError(
            f"warmup_s={config.warmup_s:g} needs a warmup_controller; pass one (e.g. "
            "sb3_tsc.controllers.MaxPressure()), set warmup_s=0, or build the env with sb3_tsc.runner.make_env"
        )
    if render_mode not in (None, "human"):
        raise ConfigError(f"render_mode '{render_mode}' is not supported; use None or 'human' (sumo-gui)")
