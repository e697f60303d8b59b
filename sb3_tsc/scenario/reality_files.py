"""A reality applied to a user's own route files: perturbed copies written into the run folder.

Driver behaviour: every ``<vType>`` gets the reality's attributes (also inside a nested
``<carFollowing-*>`` element, which SUMO still reads); with a driver spread a top-level type
becomes a ``<vTypeDistribution>`` of the same id. Vehicles, flows and trips without a ``type`` use
SUMO's ``DEFAULT_VEHTYPE``, which a route file may redefine, also as a distribution; the copies
do so unless the files define it themselves.

OD weights: flows are grouped by origin and destination (``fromTaz``/``toTaz``, ``from``/``to``,
``fromJunction``/``toJunction``, or the first and last edge of their route) and each group's
``probability``, ``vehsPerHour`` or ``period`` is scaled by its factor, renormalised so the
expected number of vehicles over the flows' time windows is unchanged. Single vehicles and trips
cannot be scaled and are refused. ``demand_level`` is SUMO's ``--scale`` (see ``inputs.py``).
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from pathlib import Path

from sb3_tsc.errors import ConfigError
from sb3_tsc.scenario.reality import CAR_FOLLOWING_ATTRIBUTES, RealityConfig, renormalised

DEFAULT_TYPE = "DEFAULT_VEHTYPE"
"""SUMO's type of a vehicle that names none."""
VEHICLE_TAGS = ("vehicle", "flow", "trip")
FLOW_END_S = 86400.0  # SUMO's end of a flow that gives none
RATE_ATTRIBUTES = ("probability", "vehsPerHour", "period")


def perturb_route_files(
    reality: RealityConfig, route_files: list[Path], folder: Path, additional_files: list[Path] = ()
) -> list[Path]:
    """Write perturbed copies of ``route_files`` into ``folder``; returns them in the same order.

    Parameters
    ----------
    reality:
        The perturbations (``demand_level`` is not applied here).
    route_files:
        The user's route files.
    folder:
        The run folder.
    additional_files:
        Additional files SUMO loads; a vType there is refused when drivers change.
    """
    trees = [_parse(path, "route file") for path in route_files]
    if reality.changes_drivers:
        for path in additional_files:
            if any(True for _ in _parse(path, "additional file").getroot().iter("vType")):
                raise ConfigError(f"reality driver behaviour applies to vTypes in route files, but additional file '{path}' defines one; move its vTypes into a route file or drop the driver settings")
        _perturb_drivers(reality, trees, route_files)
    if reality.changes_od_weights:
        _perturb_od_weights(reality, trees, route_files)
    folder.mkdir(parents=True, exist_ok=True)
    copies = []
    for k, (tree, path) in enumerate(zip(trees, route_files)):
        copy = folder / f"reality.{k}.{path.name}"  # numbered: two files may share a name
        tree.write(copy, encoding="utf-8", xml_declaration=True)
        copies.append(copy)
    return copies


def _parse(path: Path, what: str) -> ET.ElementTree:
    try:
        return ET.parse(path)
    except (OSError, ET.ParseError) as exc:
        raise ConfigError(f"reality cannot read {what} '{path}' ({exc}); it perturbs plain XML files, so unpack or fix it, or drop the reality") from None


def _perturb_drivers(reality: RealityConfig, trees: list[ET.ElementTree], paths: list[Path]) -> None:
    spread = reality.driver_spread > 0.0
    defined: set[str] = set()
    untyped = False
    for tree, path in zip(trees, paths):
        root = tree.getroot()
        for dist in root.iter("vTypeDistribution"):
            defined.add(dist.get("id"))
            if spread and (dist.find("vType") is not None or dist.get("vTypes")):
                raise ConfigError(f"reality driver_spread cannot spread the types of vTypeDistribution '{dist.get('id')}' in '{path}' (a distribution cannot hold distributions); set driver_spread = 0 or list plain vTypes")
            for vtype in dist.iter("vType"):
                _set_driver_attributes(vtype, reality.vtype_variants(dict(vtype.attrib))[0])
        for index, elem in enumerate(list(root)):
            if elem.tag == "vType":
                defined.add(elem.get("id"))
                root[index] = _perturbed_type(reality, elem)
        untyped = untyped or any(e.get("type") is None for tag in VEHICLE_TAGS for e in root.iter(tag))
    if untyped and DEFAULT_TYPE not in defined and trees:
        # first in the first file: SUMO reads the files' heads before their vehicles
        default = _perturbed_type(reality, ET.Element("vType", id=DEFAULT_TYPE))
        default.tail = "\n    "
        trees[0].getroot().insert(0, default)


def _perturbed_type(reality: RealityConfig, vtype: ET.Element) -> ET.Element:
    """The top-level ``vtype`` with the reality's driver attributes, or a distribution of its variants."""
    variants = reality.vtype_variants(dict(vtype.attrib))
    if reality.driver_spread == 0.0:
        _set_driver_attributes(vtype, variants[0])
        return vtype
    dist = ET.Element("vTypeDistribution", id=vtype.get("id"))
    dist.text, dist.tail = vtype.text or "\n        ", vtype.tail
    for variant in variants:
        member = ET.SubElement(dist, "vType")
        _set_driver_attributes(member, variant)
        member.extend(copy.deepcopy(child) for child in vtype)  # parameters, nested car-following models
        for child in member:
            _set_driver_attributes(child, variant, only_existing=True)
        member.tail = "\n        "
    member.tail = "\n    "
    return dist


def _set_driver_attributes(elem: ET.Element, attrs: dict[str, str], only_existing: bool = False) -> None:
    """Set ``attrs`` on ``elem``; a nested ``<carFollowing-*>`` gets the car-following ones it carries."""
    if only_existing:
        if elem.tag.startswith("carFollowing"):
            for key in CAR_FOLLOWING_ATTRIBUTES:
                if key in elem.attrib and key in attrs:
                    elem.set(key, attrs[key])
        return
    elem.attrib.clear()
    elem.attrib.update(attrs)
    for child in elem:
        _set_driver_attributes(child, attrs, only_existing=True)


def _perturb_od_weights(reality: RealityConfig, trees: list[ET.ElementTree], paths: list[Path]) -> None:
    routes = {r.get("id"): r.get("edges", "").split() for tree in trees for r in tree.getroot().iter("route") if r.get("id")}
    flows: list[tuple[ET.Element, tuple[str, ...], float, Path]] = []
    for tree, path in zip(trees, paths):
        for elem in tree.getroot():
            if elem.tag in ("vehicle", "trip") or (elem.tag == "flow" and not any(elem.get(a) for a in RATE_ATTRIBUTES)):
                raise ConfigError(f"reality od_weight_spread scales flows with probability, vehsPerHour or period, but '{path}' has <{elem.tag} id='{elem.get('id')}'> with a fixed number of vehicles; set od_weight_spread = 0 or write that demand as such flows")
            if elem.tag == "flow":
                flows.append((elem, _od_key(elem, routes, path), _expected_vehicles(elem, path), path))
    expected: dict[tuple[str, ...], float] = {}
    for _elem, key, n, _path in flows:
        expected[key] = expected.get(key, 0.0) + n
    factors = reality.od_factors(sorted(expected))  # sorted: the draw does not depend on file order
    scaled = renormalised(expected, factors)
    for elem, key, _n, path in flows:
        _scale_flow(elem, scaled[key] / expected[key] if expected[key] > 0 else 1.0, path)


def _od_key(flow: ET.Element, routes: dict[str, list[str]], path: Path) -> tuple[str, ...]:
    """Origin and destination of a flow."""
    for a, b in (("fromTaz", "toTaz"), ("from", "to"), ("fromJunction", "toJunction")):
        if flow.get(a) and flow.get(b):
            return (flow.get(a), flow.get(b))
    nested = flow.find("route")
    edges = nested.get("edges", "").split() if nested is not None else routes.get(flow.get("route", ""), [])
    if edges:
        return (edges[0], edges[-1])
    if flow.get("route"):
        return ("route", flow.get("route"))  # a route distribution: its own group
    raise ConfigError(f"reality od_weight_spread cannot tell the origin and destination of flow '{flow.get('id')}' in '{path}'; give it from/to or a route, or set od_weight_spread = 0")


def _number(elem: ET.Element, key: str, path: Path, default: float | None = None) -> float:
    text = elem.get(key)
    if text is None and default is not None:
        return default
    try:
        return float(text[4:-1]) if key == "period" and text.startswith("exp(") else float(text)
    except (TypeError, ValueError):
        raise ConfigError(f"reality od_weight_spread cannot read {key}='{text}' of flow '{elem.get('id')}' in '{path}'; give a number of seconds or per hour, or set od_weight_spread = 0") from None


def _expected_vehicles(flow: ET.Element, path: Path) -> float:
    """Vehicles a flow releases on average over its time window."""
    seconds = _number(flow, "end", path, FLOW_END_S) - _number(flow, "begin", path, 0.0)
    if flow.get("probability"):
        rate = _number(flow, "probability", path)
    elif flow.get("vehsPerHour"):
        rate = _number(flow, "vehsPerHour", path) / 3600.0
    elif flow.get("period", "").startswith("exp("):
        rate = _number(flow, "period", path)  # exp(rate): Poisson arrivals of that rate
    else:
        rate = 1.0 / _number(flow, "period", path)
    return max(seconds, 0.0) * rate


def _scale_flow(flow: ET.Element, factor: float, path: Path) -> None:
    if flow.get("probability"):
        p = float(flow.get("probability")) * factor
        if p > 1.0:
            raise ConfigError(f"reality od_weight_spread asks flow '{flow.get('id')}' in '{path}' for probability {p:.3g} per second; a flow releases at most one vehicle per second, lower od_weight_spread or give the flow as vehsPerHour")
        flow.set("probability", repr(p))
    elif flow.get("vehsPerHour"):
        flow.set("vehsPerHour", repr(float(flow.get("vehsPerHour")) * factor))
    elif flow.get("period", "").startswith("exp("):
        flow.set("period", f"exp({float(flow.get('period')[4:-1]) * factor!r})")
    else:
        flow.set("period", repr(float(flow.get("period")) / factor))
