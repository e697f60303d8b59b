"""Networks and demand made with SUMO's own tools: ``netgenerate`` and ``randomTrips.py``.

Any ``netgenerate`` network (grids with turn lanes, random and spider networks, joined lights)
with random trips between fringe edges: the test-bed for code paths a user's own network takes.
Both tools ship with the ``eclipse-sumo`` wheel; nothing needs ``SUMO_HOME``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from sb3_tsc.errors import ConfigError
from sb3_tsc.sumo_tools import run_tool, sumo_home


def generate_network(net_file: str | Path, netgenerate_args: list[str]) -> Path:
    """Write ``net_file`` with ``netgenerate`` and the given options (e.g. ``["--grid", ...]``)."""
    net_file = Path(net_file)
    net_file.parent.mkdir(parents=True, exist_ok=True)
    run_tool("netgenerate", [*[str(a) for a in netgenerate_args], "-o", str(net_file)])
    return net_file


def random_trips(net_file: str | Path, routes_file: str | Path, end_s: float, period_s: float, seed: int, fringe_factor: float = 10.0) -> Path:
    """Write ``routes_file``: one trip every ``period_s`` s until ``end_s`` between random edges
    (fringe edges ``fringe_factor`` times as likely), checked routable (``--validate``)."""
    home = sumo_home()
    script = home / "tools" / "randomTrips.py" if home is not None else None
    if script is None or not script.is_file():
        raise ConfigError("SUMO's randomTrips.py not found; install eclipse-sumo or set SUMO_HOME")
    routes_file = Path(routes_file)
    cmd = [
        sys.executable, str(script),
        "-n", str(net_file),
        "-e", str(end_s),
        "-p", str(period_s),
        "--fringe-factor", str(fringe_factor),
        "--validate",
        "--seed", str(seed),
        "-o", str(routes_file),
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=routes_file.parent)
    if proc.returncode != 0:
        last = (proc.stderr or proc.stdout).strip().splitlines()
        raise ConfigError(f"randomTrips.py failed: {last[-1] if last else proc.returncode}")
    return routes_file
