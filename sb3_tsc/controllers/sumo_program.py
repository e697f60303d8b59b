"""SUMO running the network's own signal programs: the baselines a traffic engineer starts from.

``static`` is the program as written in the network (fixed time with its own phases, splits and
yellow). ``actuated`` and ``delay`` are the same phases under SUMO's own adaptive logics: the
gap-based ``actuated`` type (induction loops on the approaches) and the ``delay_based`` type
(green extended while approaching vehicles lose time, read over the env's detection range). Each
green phase runs between the program's ``minDur``/``maxDur`` or, where the program gives none, the
env's minimum and maximum green. These programs are written to an additional file that SUMO loads
when it starts, so that SUMO builds their detectors itself; after the warm-up SUMO runs the lights
and the env only measures.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError

PROGRAM_TYPES = {"static": "static", "actuated": "actuated", "delay": "delay_based"}  # kind -> SUMO's tlLogic type


class SumoProgram:
    """The network's own programs, run by SUMO.

    Parameters
    ----------
    kind:
        ``static``, ``actuated`` or ``delay``.
    """

    def __init__(self, kind: str = "static") -> None:
        if kind not in PROGRAM_TYPES:
            raise ConfigError(f"unknown SUMO program kind '{kind}'; choose one of {', '.join(PROGRAM_TYPES)}")
        self.kind = kind

    @property
    def program_id(self) -> str:
        return f"sb3-{self.kind}"

    def prepare(self, env: Any) -> None:
        """Before the first ``reset``: write this kind's programs for SUMO to load at its start."""
        if self.kind == "static":
            return
        path = Path(env.work_dir) / f"programs-{self.kind}.add.xml"
        write_programs(env.inputs.net_file, env.lights, env.config.program_id, self.kind, env.config, path)
        env.load_additional_file(path)

    def reset(self, env: Any) -> None:
        api = env.sim.api
        for light in env.lights:
            if self.kind == "static":
                api.trafficlight.setProgram(light, env.lights[light].program_id)
            else:
                api.trafficlight.setProgram(light, self.program_id)
        env.release_signals()

    def act(self, env: Any) -> dict[str, int]:
        return {}


def write_programs(net_file: str | Path, lights: Any, program_id: str | None, kind: str, config: Any, path: str | Path) -> Path:
    """Write each light's program as SUMO's ``kind`` logic into an additional file.

    Parameters
    ----------
    net_file:
        The network (``.net.xml`` or ``.net.xml.gz``).
    lights:
        Ids of the lights to write.
    program_id:
        The program to start from (default: each light's first, as the env reads it).
    kind:
        ``actuated`` or ``delay``.
    config:
        The env's :class:`EnvConfig`: its min/max green bound phases the program leaves open, its
        detection range is the delay-based logic's.
    path:
        The file to write.
    """
    import sumolib

    wanted = set(lights)
    programs: dict[str, ET.Element] = {}
    with sumolib.openz(str(net_file)) as handle:
        for _event, elem in ET.iterparse(handle):
            if elem.tag == "tlLogic" and elem.get("id") in wanted and elem.get("id") not in programs:
                if program_id is None or elem.get("programID") == program_id:
                    programs[elem.get("id")] = copy.deepcopy(elem)
            elif elem.tag == "edge":
                elem.clear()  # large networks: keep only the programs in memory
    root = ET.Element("additional")
    timing = config.timing
    for light in sorted(programs):
        logic = programs[light]
        logic.set("type", PROGRAM_TYPES[kind])
        logic.set("programID", f"sb3-{kind}")
        for phase in logic.findall("phase"):
            state = phase.get("state", "")
            green = any(ch in "Gg" for ch in state) and not any(ch in "yY" for ch in state)
            low, high = phase.get("minDur"), phase.get("maxDur")
            if green and (low is None or high is None or float(low) >= float(high)):
                duration = min(max(float(phase.get("duration")), timing.min_green_s), timing.max_green_s)
                phase.set("duration", f"{duration:g}")
                phase.set("minDur", f"{timing.min_green_s:g}")
                phase.set("maxDur", f"{timing.max_green_s:g}")
        if kind == "delay" and config.detection_range_m > 0 and logic.find("param[@key='detectorRange']") is None:
            ET.SubElement(logic, "param", key="detectorRange", value=f"{config.detection_range_m:g}")
        root.append(logic)
    ET.indent(root)
    path = Path(path)
    ET.ElementTree(root).write(path, encoding="unicode", xml_declaration=False)
    return path
