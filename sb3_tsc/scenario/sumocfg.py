"""Reading a user's SUMO configuration (``.sumocfg``): its files, its times and its scale, each
refused in one line naming the file and the element when SUMO could not use it."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from sb3_tsc.errors import ScenarioError


def read_sumocfg(cfg: str | Path) -> ET.Element:
    """The root element of a SUMO configuration; a missing or malformed file is a one-line
    :class:`~sb3_tsc.errors.ScenarioError`."""
    if not Path(cfg).is_file():
        raise ScenarioError(f"SUMO configuration '{cfg}' does not exist; check the path")
    try:
        return ET.parse(cfg).getroot()
    except ET.ParseError as exc:  # e.g. a file cut short: "no element found", "unclosed token"
        problem = " ".join(str(exc).split())
        raise ScenarioError(f"SUMO configuration '{cfg}' is not well-formed XML ({problem}); repair the file or write it again") from None


# what each time option of a configuration must be, as said in its error
TIME_FIXES = {
    "begin": "give seconds >= 0 (e.g. 0) or h:m:s",
    "end": "give a time after begin, in seconds or h:m:s, or -1 for no end",
    "step-length": "give seconds > 0 (e.g. 1)",
}
NO_END = -1.0  # SUMO's default end: run until the routes are done


def sumocfg_times(cfg: str | Path) -> tuple[float, float | None]:
    """``(begin, end)`` of a SUMO configuration in seconds (begin 0 and end None when not set).

    Times may be seconds or ``[d:]h:m:s``, as SUMO reads them. Raises
    :class:`~sb3_tsc.errors.ScenarioError` naming the file and the element for a begin, end or
    step-length that is not a finite time, a negative begin, a step-length that is not positive,
    or an end that is not after the begin (SUMO would refuse them with less to go on).
    """
    found: dict[str, tuple[float, str]] = {}
    for elem in read_sumocfg(cfg).iter():
        if elem.tag in TIME_FIXES and elem.get("value"):
            text = elem.get("value").strip()
            found[elem.tag] = (_time_s(cfg, elem.tag, text), text)

    def refuse(tag: str, problem: str) -> None:
        raise ScenarioError(f"configuration '{cfg}': <{tag} value=\"{found[tag][1]}\"/> {problem}; {TIME_FIXES[tag]}")

    for tag, (seconds, _text) in found.items():
        if not math.isfinite(seconds):  # NaN passes every comparison below
            refuse(tag, "is not a finite time")
    begin = found.get("begin", (0.0, "0"))[0]
    if begin < 0:
        refuse("begin", "is negative")
    if "step-length" in found and found["step-length"][0] <= 0:
        refuse("step-length", "is not positive")
    end = found["end"][0] if "end" in found and found["end"][0] != NO_END else None
    if end is not None and end <= begin:
        refuse("end", f"is not after the begin, {begin:g} s")
    return begin, end


def sumo_time_s(text: str) -> float | None:
    """A SUMO time in seconds: ``s``, ``m:s``, ``h:m:s`` or ``d:h:m:s`` (None: not a time)."""
    try:
        parts = [float(x) for x in text.split(":")]
    except ValueError:
        return None
    seconds = 0.0
    for part, unit in zip(reversed(parts), (1.0, 60.0, 3600.0, 86400.0)):
        seconds += part * unit
    return seconds


def _time_s(cfg: str | Path, tag: str, text: str) -> float:
    """A time of a SUMO configuration in seconds; one line naming the file and element if it is none."""
    seconds = sumo_time_s(text)
    if seconds is None:
        raise ScenarioError(f"configuration '{cfg}': <{tag} value=\"{text}\"/> is not a time; {TIME_FIXES[tag]}")
    return seconds


def sumocfg_route_files(cfg: str | Path) -> list[Path]:
    """The route files a SUMO configuration names (relative paths resolved from its folder)."""
    return cfg_files(Path(cfg), "route-files")


def cfg_files(cfg: Path, key: str) -> list[Path]:
    """The files a SUMO configuration lists under ``key``, relative paths resolved from its folder."""
    root = read_sumocfg(cfg)
    for elem in root.iter(key):
        value = elem.get("value")
        if value:
            paths = [Path(v.strip()) for v in value.split(",") if v.strip()]
            return [p if p.is_absolute() else (cfg.parent / p) for p in paths]
    return []


def cfg_value_text(cfg: Path, key: str) -> str | None:
    """The ``value`` a SUMO configuration gives option ``key`` (None when it gives none)."""
    for elem in read_sumocfg(cfg).iter(key):
        if elem.get("value"):
            return elem.get("value").strip()
    return None


def cfg_scale(cfg: Path) -> float:
    text = cfg_value_text(cfg, "scale") or "1"
    try:
        return float(text)
    except ValueError:
        raise ScenarioError(f"configuration '{cfg}': scale '{text}' is not a number; give a factor such as 1") from None


def cfg_file(cfg: Path, key: str) -> Path | None:
    paths = cfg_files(cfg, key)
    return paths[0] if paths else None
