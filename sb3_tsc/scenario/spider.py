"""A non-grid test network: SUMO's radial "spider" network with random trips.

Built with SUMO's own tools (``netgenerate --spider`` and ``randomTrips.py``): rings of junctions
around a centre, joined by radial arms, every junction signalised, two lanes per direction.
Intersections differ in their number of approaches (3, 4 or all arms at the centre) and of
signal stages, unlike the grid, so it exercises the code paths a user's own network takes.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from sb3_tsc.errors import ConfigError
from sb3_tsc.sumo_tools import run_tool, sumo_home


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
    net = folder / "spider.net.xml"
    run_tool(
        "netgenerate",
        [
            "--spider",
            "--spider.arm-number", str(spec.arms),
            "--spider.circle-number", str(spec.circles),
            "--spider.space-radius", str(spec.ring_spacing_m),
            "--default.lanenumber", str(spec.lanes),
            "--default.speed", str(spec.speed_m_s),
            "--default-junction-type", "traffic_light",
            "--tls.guess", "true",
            "--no-turnarounds", "true",
            "--seed", str(spec.seed),
            "-o", str(net),
        ],
    )
    home = sumo_home()
    script = home / "tools" / "randomTrips.py" if home is not None else None
    if script is None or not script.is_file():
        raise ConfigError("SUMO's randomTrips.py not found; install eclipse-sumo or set SUMO_HOME")
    routes = folder / "trips.rou.xml"
    cmd = [
        sys.executable, str(script),
        "-n", str(net),
        "-e", str(end_s),
        "-p", str(spec.trip_period_s),
        "--fringe-factor", "10",
        "--validate",
        "--seed", str(spec.seed),
        "-o", str(routes),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=folder)
    if proc.returncode != 0:
        last = (proc.stderr or proc.stdout).strip().splitlines()
        raise ConfigError(f"randomTrips.py failed: {last[-1] if last else proc.returncode}")
    return net, routes
