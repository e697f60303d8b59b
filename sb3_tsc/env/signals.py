"""Signal timing rules shared by every controller (thesis Algorithm 8).

A traffic light shows one *stage* (a green phase of its program) at a time. Every control step
the controller asks for a stage; :class:`StageTimer` decides what the light does:

* while the current stage has run less than ``min_green_s`` the request is ignored;
* a request for another stage switches to it;
* when the current stage has run ``max_green_s`` or more and the request is to keep it, the
  light is forced on to the next stage in program order.

Elapsed time counts from the moment of the switch, with the yellow/all-red transition included,
as Algorithm 8 counts it (its timer is reset at the switch and advances by whole control steps).
"""

from __future__ import annotations

from dataclasses import dataclass

from sb3_tsc.errors import ConfigError, check_setting_types

GREEN = "Gg"


@dataclass(frozen=True)
class SignalTiming:
    """Timing rules of every traffic light.

    Parameters
    ----------
    control_step_s:
        Seconds between two decisions (thesis: 5).
    yellow_s:
        Yellow shown to movements losing green at a switch (thesis: 3 s of "yellow and all-red").
    all_red_s:
        All-red after the yellow, for movements not green in both stages (default 0: the
        thesis's 3 s interval is spent on yellow).
    min_green_s, max_green_s:
        Minimum and maximum stage time (thesis: 10 and 60).
    """

    control_step_s: float = 5.0
    yellow_s: float = 3.0
    all_red_s: float = 0.0
    min_green_s: float = 10.0
    max_green_s: float = 60.0

    def __post_init__(self) -> None:
        check_setting_types(self, "timing")
        for name in ("control_step_s", "min_green_s", "max_green_s"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"{name}={getattr(self, name)} is not positive; give a duration > 0 s")
        if self.yellow_s < 0 or self.all_red_s < 0:
            raise ConfigError("yellow_s and all_red_s must be >= 0")
        if self.min_green_s > self.max_green_s:
            raise ConfigError(
                f"min_green_s={self.min_green_s} is above max_green_s={self.max_green_s}; "
                "make the minimum green at most the maximum"
            )
        if self.control_step_s <= self.yellow_s + self.all_red_s:
            raise ConfigError(
                f"control_step_s={self.control_step_s} is not longer than the transition "
                f"(yellow_s + all_red_s = {self.yellow_s + self.all_red_s}); lengthen the control step "
                "or shorten the yellow"
            )

    @property
    def transition_s(self) -> float:
        return self.yellow_s + self.all_red_s


class StageTimer:
    """Tracks the active stage of one traffic light and applies the min/max green rules.

    Parameters
    ----------
    n_stages:
        Number of stages of the light.
    timing:
        The shared timing rules.
    initial_stage:
        Stage active at the start of the episode.
    """

    def __init__(self, n_stages: int, timing: SignalTiming, initial_stage: int = 0) -> None:
        if n_stages < 1:
            raise ConfigError("a traffic light needs at least one stage")
        self.n_stages = n_stages
        self.timing = timing
        self.stage = initial_stage
        self.elapsed_s = 0.0

    @property
    def can_switch(self) -> bool:
        """True when a request for another stage would be honoured now."""
        return self.n_stages > 1 and self.elapsed_s >= self.timing.min_green_s

    @property
    def has_choice(self) -> bool:
        """True when the agent's request decides the next stage: past the minimum green, before the
        maximum (a decision point of thesis Algorithm 8)."""
        return self.can_switch and not self.must_switch

    @property
    def must_switch(self) -> bool:
        """True when the maximum green is reached and the next decision switches regardless."""
        return self.n_stages > 1 and self.elapsed_s >= self.timing.max_green_s

    def decide(self, requested: int) -> int:
        """Apply the rules to a requested stage; return the stage to show next (maybe the same)."""
        if not self.can_switch:
            return self.stage
        if requested != self.stage:
            return requested
        if self.must_switch:
            return (self.stage + 1) % self.n_stages
        return self.stage

    def commit(self, stage: int, dt_s: float) -> bool:
        """Show ``stage`` for the next ``dt_s`` seconds; return True if that is a switch."""
        switched = stage != self.stage
        if switched:
            self.stage = stage
            self.elapsed_s = 0.0
        self.elapsed_s += dt_s
        return switched


def transition_states(from_state: str, to_state: str) -> tuple[str, str]:
    """Yellow and all-red signal strings shown between two stages.

    Links green in both stages keep their green; links losing green show yellow and then red;
    all others are red.
    """
    if len(from_state) != len(to_state):
        raise ValueError("signal states of one traffic light must have equal length")
    yellow, red = [], []
    for a, b in zip(from_state, to_state):
        both = a in GREEN and b in GREEN
        yellow.append(a if both else ("y" if a in GREEN else "r"))
        red.append(a if both else "r")
    return "".join(yellow), "".join(red)


def check_whole_steps(timing: SignalTiming, step_length_s: float, clearances: dict[str, tuple[float, float]]) -> None:
    """Refuse timings SUMO cannot run as given.

    SUMO advances in whole simulation steps of ``step_length_s``: a control step, yellow or
    all-red that is not a whole number of them would silently run at another length.

    Parameters
    ----------
    timing:
        The shared timing rules.
    step_length_s:
        SUMO's simulation step (its ``step-length``; 1 s by default).
    clearances:
        Each light's ``(yellow_s, all_red_s)``.
    """

    def whole(value: float, least: int) -> bool:
        steps = value / step_length_s
        return abs(steps - round(steps)) <= 1e-6 and round(steps) >= least

    fix = f"a multiple of SUMO's {step_length_s:g} s step (or a SUMO step-length that divides it)"
    if not whole(timing.control_step_s, 1):
        raise ConfigError(f"control_step_s={timing.control_step_s:g} (--control-step-s) is not a whole number of SUMO's {step_length_s:g} s steps; give {fix}")
    for light, (yellow_s, all_red_s) in clearances.items():
        for name, value in (("yellow", yellow_s), ("all-red", all_red_s)):
            if not whole(value, 0):
                raise ConfigError(
                    f"traffic light '{light}' has {value:g} s {name}, not a whole number of SUMO's {step_length_s:g} s steps; "
                    f"give --{name}-s {fix}"
                )
