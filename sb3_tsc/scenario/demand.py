"""Random-trip demand between the permitted OD pairs of the grid (thesis Table 1, section 5.2).

Each permitted origin-destination pair releases a vehicle with probability ``p`` every second.
This is exactly SUMO's ``<flow probability=...>``, so the demand is written as one flow per OD
pair and period and SUMO draws the vehicles with its own seeded generator. Flows give only the
origin and destination edges: every vehicle carries a rerouting device and is routed by current
travel time when it departs.

Permitted pairs are the reachable ones. Traffic only moves east (rows) or south (columns), so
row origin ``In0r`` reaches the exits of rows ``k >= r`` and every column exit, and column origin
``In1c`` reaches the exits of columns ``k >= c`` and every row exit (52 pairs on 4 x 4).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from sb3_tsc.errors import ConfigError
from sb3_tsc.scenario.grid import GridSpec
from sb3_tsc.scenario.reality import RealityConfig

READINGS = ("per_pair", "per_origin")
"""How Table 1's p is read: every OD pair releases a trip with probability p each second
(``per_pair``, the literal reading), or every origin releases one with probability p each second,
its destination drawn uniformly from that origin's permitted ones (``per_origin``)."""


@dataclass(frozen=True)
class DemandSchedule:
    """Per-second release probability p, one value per period of equal length, and how to read it.

    Parameters
    ----------
    name:
        Label used in outputs.
    probabilities:
        One probability per period, each in [0, 1]. The episode is split into
        ``len(probabilities)`` periods of equal length, so a shorter episode keeps the shape.
    reading:
        ``per_pair`` (p for every OD pair) or ``per_origin`` (p for every origin, spread evenly over
        its destinations); see :data:`READINGS`.
    scale:
        Every probability is multiplied by this factor (1: as written).
    """

    name: str
    probabilities: tuple[float, ...]
    reading: str = "per_pair"
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not self.probabilities:
            raise ConfigError(f"demand schedule '{self.name}' has no periods; give at least one probability")
        if self.reading not in READINGS:
            raise ConfigError(f"unknown demand reading '{self.reading}'; choose one of {', '.join(READINGS)}")
        if not 0.0 < float(self.scale) < float("inf"):
            raise ConfigError(f"demand scale {self.scale} is not a positive number; give a factor > 0 (1: as written)")
        for p in self.probabilities:
            if not 0.0 <= float(p) <= 1.0:
                raise ConfigError(
                    f"demand probability {p} in schedule '{self.name}' is outside [0, 1]; "
                    "give a per-second release probability"
                )
            if not float(p) * float(self.scale) <= 1.0:
                raise ConfigError(
                    f"demand probability {p} times scale {self.scale} in schedule '{self.name}' is above 1; "
                    "a source releases at most one trip per second, lower the scale"
                )

    def pair_probabilities(self, spec: GridSpec, p: float) -> dict[tuple[str, str], float]:
        """Per-second release probability of every permitted OD pair for a period of value ``p``."""
        pairs = permitted_od_pairs(spec)
        if self.reading == "per_pair":
            return {pair: p * self.scale if self.scale != 1.0 else p for pair in pairs}
        destinations: dict[str, int] = {}
        for origin, _dest in pairs:
            destinations[origin] = destinations.get(origin, 0) + 1
        return {(o, d): p * self.scale / destinations[o] for o, d in pairs}

    def periods(self, episode_s: float) -> list[tuple[float, float, float]]:
        """``(begin_s, end_s, p)`` of each period for an episode of ``episode_s`` seconds."""
        if episode_s <= 0:
            raise ConfigError(f"episode length {episode_s} s is not positive; give a duration > 0")
        n = len(self.probabilities)
        edges = [round(episode_s * k / n, 3) for k in range(n + 1)]
        return [(edges[k], edges[k + 1], float(self.probabilities[k])) for k in range(n)]


# The test schedule as the text of section 5.6.3 gives it: medium, low (0.03), high (0.25), medium.
# Its figure is missing; which medium value (0.15 or 0.18) comes first is not certain. We take
# them in the order the text lists them.
TEST_PROBABILITIES = (0.15, 0.03, 0.25, 0.18)
# The training values are not in the text. These four differ from every test value, span the same
# range (one low, one medium-low, two saturating) and come in another order, so the test demand
# stays unseen in both level and sequence.
TRAIN_PROBABILITIES = (0.10, 0.20, 0.05, 0.22)
# How Table 1 is read by default, chosen by the calibration study (results/calibration/: Max
# Pressure on the train schedule and validation seeds, no vehicle dropped): every origin releases a
# trip with probability 1.5 p each second, spread over its permitted destinations. Of the readings
# tried it is the one whose Max Pressure queue and fuel come closest to the thesis's (139.2 veh and
# 403.0 ml/s against 171.4 and 403.7). Read literally (p for each of the 52 OD pairs), most of the
# demand never enters the network; that reading stays by name.
CALIBRATED_READING = {"reading": "per_origin", "scale": 1.5}
TEST_SCHEDULE = DemandSchedule("test", TEST_PROBABILITIES, **CALIBRATED_READING)
TRAIN_SCHEDULE = DemandSchedule("train", TRAIN_PROBABILITIES, **CALIBRATED_READING)
TEST_LITERAL = DemandSchedule("test-literal", TEST_PROBABILITIES)
TRAIN_LITERAL = DemandSchedule("train-literal", TRAIN_PROBABILITIES)

SCHEDULES: dict[str, DemandSchedule] = {s.name: s for s in (TRAIN_SCHEDULE, TEST_SCHEDULE, TRAIN_LITERAL, TEST_LITERAL)}


def schedule_by_name(name: str) -> DemandSchedule:
    """The built-in schedule called ``name``: ``train``, ``test`` (calibrated), ``train-literal``, ``test-literal``."""
    try:
        return SCHEDULES[name]
    except KeyError:
        raise ConfigError(f"unknown demand '{name}'; choose one of {', '.join(SCHEDULES)}") from None


def permitted_od_pairs(spec: GridSpec) -> list[tuple[str, str]]:
    """Permitted (origin, destination) pairs of a grid, origins in table order."""
    rows = range(1, spec.rows + 1)
    cols = range(1, spec.cols + 1)
    pairs: list[tuple[str, str]] = []
    for r in rows:
        o = spec.row_origin(r)
        pairs += [(o, spec.row_exit(k)) for k in rows if k >= r]
        pairs += [(o, spec.col_exit(k)) for k in cols]
    for c in cols:
        o = spec.col_origin(c)
        pairs += [(o, spec.row_exit(k)) for k in rows]
        pairs += [(o, spec.col_exit(k)) for k in cols if k >= c]
    return pairs


@dataclass(frozen=True)
class VehicleSpec:
    """The single vehicle type of the thesis.

    Parameters
    ----------
    length_m, min_gap_m:
        Vehicle length and standstill gap (thesis: 5 m and 2 m).
    emission_class:
        SUMO emission class used for fuel. HBEFA3 is the family the thesis used (HBEFA v3.1);
        ``HBEFA3/PC_G_EU4`` is a Euro 4 petrol car, SUMO's long-time default.
    """

    length_m: float = 5.0
    min_gap_m: float = 2.0
    emission_class: str = "HBEFA3/PC_G_EU4"


def write_demand(
    spec: GridSpec,
    schedule: DemandSchedule,
    episode_s: float,
    path: str | Path,
    vehicle: VehicleSpec = VehicleSpec(),
    reality: RealityConfig | None = None,
) -> Path:
    """Write the flows of ``schedule`` over ``episode_s`` seconds to a SUMO route file.

    Parameters
    ----------
    spec, schedule, episode_s:
        Grid, demand and episode length.
    path:
        Route file to write.
    vehicle:
        The vehicle type of every flow (``car``).
    reality:
        Driver behaviour and demand perturbations to write in (None: none).
    """
    path = Path(path)
    periods = schedule.periods(episode_s)
    lines = ["<routes>", *_vehicle_type_lines(vehicle, reality)]
    for k, ((begin, end, _p), pairs) in enumerate(zip(periods, period_pair_probabilities(spec, schedule, reality))):
        for (origin, dest), q in pairs.items():
            lines.append(
                f'    <flow id="{origin}-{dest}.{k}" type="car" begin="{begin}" end="{end}" '
                f'from="{spec.origin_edge(origin)}" to="{spec.exit_edge(dest)}" probability="{q}" '
                'departLane="best" departSpeed="max"/>'
            )
    lines.append("</routes>")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def period_pair_probabilities(
    spec: GridSpec, schedule: DemandSchedule, reality: RealityConfig | None = None
) -> list[dict[tuple[str, str], float]]:
    """Per-second release probability of every OD pair in each period (empty when the period has none).

    ``reality`` reshapes the periods, weights the OD pairs and scales the level; a probability it
    pushes above 1 is a ``ConfigError``.
    """
    values = schedule.probabilities if reality is None else reality.reshape(schedule.probabilities, schedule.name)
    out: list[dict[tuple[str, str], float]] = []
    for k, p in enumerate(float(v) for v in values):
        pairs = schedule.pair_probabilities(spec, p) if p > 0.0 else {}
        if reality is not None and pairs:
            pairs = reality.scale_rates(pairs)
            (origin, dest), q = max(pairs.items(), key=lambda item: item[1])
            if q > 1.0:
                raise ConfigError(
                    f"reality demand_level={reality.demand_level} and od_weight_spread={reality.od_weight_spread} ask OD pair "
                    f"{origin}->{dest} for probability {q:.3g} per second in period {k} of schedule '{schedule.name}'; "
                    "a source releases at most one vehicle per second, lower demand_level"
                )
        out.append(pairs)
    return out


def _vehicle_type_lines(vehicle: VehicleSpec, reality: RealityConfig | None) -> list[str]:
    """The ``car`` vType, or with a driver spread a ``car`` vTypeDistribution of drawn types."""
    attrs = {"id": "car", "length": f"{vehicle.length_m}", "minGap": f"{vehicle.min_gap_m}", "emissionClass": vehicle.emission_class}
    if reality is None or not reality.changes_drivers:
        return [f"    <vType {_xml_attributes(attrs)}/>"]
    variants = reality.vtype_variants(attrs)
    if reality.driver_spread == 0.0:
        return [f"    <vType {_xml_attributes(variants[0])}/>"]
    return ['    <vTypeDistribution id="car">', *(f"        <vType {_xml_attributes(v)}/>" for v in variants), "    </vTypeDistribution>"]


def _xml_attributes(attrs: dict[str, str]) -> str:
    return " ".join(f"{key}={quoteattr(value)}" for key, value in attrs.items())
