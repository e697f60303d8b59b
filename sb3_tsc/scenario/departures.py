"""When a scenario's demand ends: the last departure in its route files.

An episode on a user's network without a stated end (``--net/--routes``, or a ``.sumocfg``
without ``<end>``) lasts until the last vehicle is due to depart, so that no mean is taken over
an empty network after the demand is over.
"""

from __future__ import annotations

import gzip
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Iterable

from sb3_tsc.errors import ScenarioError
from sb3_tsc.scenario.sumocfg import sumo_time_s

# elements that depart at one time, and those that depart until their end
_SINGLE = {"vehicle", "trip", "person", "container"}
_REPEATED = {"flow", "personFlow", "containerFlow"}
_NEVER_ENDS = 86400.0  # SUMO's default end of a flow without one: no end to take from it


def _time(text: str | None) -> float | None:
    """A departure time in seconds (``triggered`` and the like: None)."""
    seconds = None if text is None else sumo_time_s(text)
    return seconds if seconds is not None and math.isfinite(seconds) else None


def last_departure_s(route_files: Iterable[str | Path]) -> float | None:
    """The latest departure time (s) of any vehicle, person or flow in ``route_files``; None when
    they hold none with a time (or only flows without an end)."""
    latest: float | None = None
    for path in route_files:
        path = Path(path)
        opener = gzip.open if path.suffix == ".gz" else open
        try:
            with opener(path, "rb") as f:
                for _, element in ET.iterparse(f):
                    tag = element.tag
                    if tag in _SINGLE:
                        t = _time(element.get("depart"))
                    elif tag in _REPEATED:
                        t = _time(element.get("end"))
                        t = None if t is None or t >= _NEVER_ENDS else t
                    else:
                        continue
                    if t is not None and (latest is None or t > latest):
                        latest = t
                    element.clear()
        except (ET.ParseError, OSError, EOFError) as exc:
            raise ScenarioError(f"route file '{path}' cannot be read ({' '.join(str(exc).split())}); give a SUMO route file") from None
    return latest
