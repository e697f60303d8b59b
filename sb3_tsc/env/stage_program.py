"""The env's own signal program: every stage and every transition between two stages, for SUMO to run.

Each light gets one static program holding its stages as green phases that never end on their
own, and, for every ordered pair of stages, the yellow and the all-red shown between them, each
pointing (``next``) at the phase that follows it. A switch is then a single ``setPhase`` call at
the start of a control step: SUMO itself moves the light from yellow to all-red to the new green
at the right moments, so the env runs SUMO once per control step instead of once per change, and
SUMO refreshes the env's subscription once.

The program is written to an additional file that SUMO loads when it starts, under
:data:`PROGRAM_ID`; the light's own programs are left as they are.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_tsc.env.signals import SignalTiming, StageTimer, transition_states
from sb3_tsc.errors import ConfigError

PROGRAM_ID = "sb3-tsc-stages"
# a green that outlasts any episode: the env, not the program, decides when it ends
_HOLD_S = 1.0e9


@dataclass(frozen=True)
class StageProgram:
    """One light's phases and where each switch starts.

    Parameters
    ----------
    phases:
        ``(duration_s, state, next_phase)`` of every phase; the stages first, in stage order.
    switch_phase:
        ``(from_stage, to_stage)`` -> the phase a switch starts with (its yellow, its all-red, or
        the new green when the light has no clearance).
    """

    phases: tuple[tuple[float, str, int], ...]
    switch_phase: dict[tuple[int, int], int]


def stage_program(stages: list[str], yellow_s: float, all_red_s: float) -> StageProgram:
    """The phases of a light with signal states ``stages`` and the given clearance times."""
    phases: list[tuple[float, str, int]] = [(_HOLD_S, state, k) for k, state in enumerate(stages)]
    switch_phase: dict[tuple[int, int], int] = {}
    for i in range(len(stages)):
        for j in range(len(stages)):
            if i == j:
                continue
            yellow, red = transition_states(stages[i], stages[j])
            clearance = [(s, state) for s, state in ((yellow_s, yellow), (all_red_s, red)) if s > 0]
            switch_phase[(i, j)] = len(phases) if clearance else j
            for k, (duration_s, state) in enumerate(clearance):
                following = len(phases) + 1 if k + 1 < len(clearance) else j
                phases.append((duration_s, state, following))
    return StageProgram(tuple(phases), switch_phase)


def write_stage_programs(programs: dict[str, StageProgram], path: str | Path) -> Path:
    """Write every light's :class:`StageProgram` as a SUMO additional file under :data:`PROGRAM_ID`."""
    root = ET.Element("additional")
    for light, program in programs.items():
        logic = ET.SubElement(root, "tlLogic", id=light, type="static", programID=PROGRAM_ID, offset="0")
        for duration_s, state, following in program.phases:
            ET.SubElement(logic, "phase", duration=f"{duration_s:.3f}", state=state, next=str(following))
    path = Path(path)
    ET.ElementTree(root).write(path, encoding="unicode", xml_declaration=False)
    return path


def light_clearance(spec: Any, timing: SignalTiming, from_program: bool) -> tuple[float, float]:
    """Yellow and all-red seconds of light ``spec``'s switches: its program's (where it has a
    yellow phase and ``from_program``), else ``timing``'s; a one-line error when they leave no
    green within a control step."""
    if from_program and spec.program_yellow_s is not None:
        yellow, all_red = spec.program_yellow_s, spec.program_all_red_s
    else:
        yellow, all_red = timing.yellow_s, timing.all_red_s
    if yellow + all_red >= timing.control_step_s:
        raise ConfigError(
            f"traffic light '{spec.id}' has {yellow:g} s yellow and {all_red:g} s all-red in its program, no shorter than "
            f"the {timing.control_step_s:g} s control step; give --control-step-s longer than {yellow + all_red:g} s, "
            "or --yellow-s/--all-red-s (clearance_from_program = false) to use your own clearance"
        )
    return yellow, all_red


def take_back(api: Any, lights: dict[str, Any], timing: SignalTiming) -> dict[str, StageTimer]:
    """Put every light back on the env's program after SUMO ran its own (a warm-up under the
    network's program): each at the stage closest to the state it shows now (most links green
    in both), that stage starting afresh; return the new timers."""
    timers = {}
    for light, spec in lights.items():
        now = api.trafficlight.getRedYellowGreenState(light)
        shared = [sum(a in "Gg" and b in "Gg" for a, b in zip(now, stage)) for stage in spec.stages]
        stage = shared.index(max(shared))
        api.trafficlight.setProgram(light, PROGRAM_ID)
        api.trafficlight.setPhase(light, stage)  # the stages are the program's first phases
        timers[light] = StageTimer(spec.n_stages, timing, initial_stage=stage)
    return timers
