"""SUMO running the network's own signal programs: the baselines a traffic engineer starts from.

``static`` is the program as written in the network (fixed time with its own phases, splits and
yellow); ``actuated`` is the same phases under SUMO's gap-based actuated logic (``type=
"actuated"``), each green phase between the program's ``minDur``/``maxDur`` or, where the
program gives none, the env's minimum and maximum green. After the warm-up SUMO runs the lights
itself and the env only measures. (SUMO's ``delay_based`` logic cannot be created while the
simulation runs: libsumo 1.28 crashes, so it is not offered.)
"""

from __future__ import annotations

from typing import Any

from sb3_tsc.errors import ConfigError

PROGRAM_KINDS = {"static": 0, "actuated": 3}  # TraCI's tlLogic type codes


class SumoProgram:
    """The network's own programs, run by SUMO.

    Parameters
    ----------
    kind:
        ``static`` or ``actuated``.
    """

    def __init__(self, kind: str = "static") -> None:
        if kind not in PROGRAM_KINDS:
            raise ConfigError(f"unknown SUMO program kind '{kind}'; choose one of {', '.join(PROGRAM_KINDS)}")
        self.kind = kind

    def reset(self, env: Any) -> None:
        api = env.sim.api
        timing = env.config.timing
        for light in env.lights:
            logics = api.trafficlight.getAllProgramLogics(light)
            wanted = env.config.program_id
            original = next((g for g in logics if g.programID == wanted), logics[0]) if wanted else logics[0]
            if self.kind == "static":
                api.trafficlight.setProgram(light, original.programID)
                continue
            phases = []
            for p in original.phases:
                green = any(ch in "Gg" for ch in p.state) and not any(ch in "yY" for ch in p.state)
                own_range = p.minDur < p.maxDur
                low, high = (p.minDur, p.maxDur) if own_range or not green else (timing.min_green_s, timing.max_green_s)
                phases.append(api.trafficlight.Phase(max(low, min(p.duration, high)), p.state, low, high))
            logic = api.trafficlight.Logic(f"sb3-{self.kind}", PROGRAM_KINDS[self.kind], 0, phases)
            api.trafficlight.setProgramLogic(light, logic)
        env.release_signals()

    def act(self, env: Any) -> dict[str, int]:
        return {}
