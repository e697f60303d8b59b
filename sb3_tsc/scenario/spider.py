"""A non-grid test network: SUMO's radial "spider" network with random trips.

Built with SUMO's own tools (``netgenerate --spider`` and ``randomTrips.py``): rings of junctions
around a centre, joined by radial arms, every junction signalised, two lanes per direction.
Intersections differ in their number of approaches (3, 4 or all arms at the centre) and of
signal stages, unlike the grid, so it exercises the code paths a user's own network takes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sb3_tsc.scenario.generated import generate_network, random_trips


@dataclass(frozen=True)
class SpiderSpec:
    """A spider network and its random demand.

    Parameters
    ----------
    arms:
        Radial arms.
    circles:
        Rings of junctions around the centre.
    ring_spacing_m:
        Distance between rings.
    lanes:
        Lanes per direction.
    speed_m_s:
        Speed limit (11.11 m/s = 40 km/h).
    trip_period_s:
        One trip every ``trip_period_s`` seconds between random fringe edges.
    seed:
        Seed of ``randomTrips.py``.
    """

    arms: int = 6
    circles: int = 3
    ring_spacing_m: float = 150.0
    lanes: int = 2
    speed_m_s: float = 11.11
    trip_period_s: float = 0.6
    seed: int = 1


def build_spider(folder: str | Path, spec: SpiderSpec = SpiderSpec(), end_s: float = 3600.0) -> tuple[Path, Path]:
    """Write ``spider.net.xml`` and ``trips.rou.xml`` (trips until ``end_s``) into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    net = generate_network(
        folder / "spider.net.xml",
        [
            "--spider",
            "--spider.arm-number", spec.arms,
            "--spider.circle-number", spec.circles,
            "--spider.space-radius", spec.ring_spacing_m,
            "--default.lanenumber", spec.lanes,
            "--default.speed", spec.speed_m_s,
            "--default-junction-type", "traffic_light",
            "--tls.guess", "true",
            "--no-turnarounds", "true",
            "--seed", spec.seed,
        ],
    )  # fmt: skip
    return net, random_trips(net, folder / "trips.rou.xml", end_s, spec.trip_period_s, spec.seed)
