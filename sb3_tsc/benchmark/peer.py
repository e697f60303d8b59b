"""The peer env run side by side with ``--peer sumo-rl``: sumo-rl 1.4.5's ``SumoEnvironment``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.timing import peak_rss_mb


def peer_package() -> Path:
    """The installed sumo-rl package folder (found without importing it: it needs SUMO_HOME)."""
    import importlib.util

    spec = importlib.util.find_spec("sumo_rl")
    if spec is None or spec.origin is None:
        raise SystemExit("--peer sumo-rl needs the peer installed: pip install -e '.[peer]' (sumo-rl 1.4.5)")
    return Path(spec.origin).parent


def run_peer(network: dict[str, Any], seconds: float, seed: int) -> dict[str, float]:
    """sumo-rl's ``SumoEnvironment`` (its gym dict interface, libsumo) with random actions under the
    same timing rules: wall s, SUMO step s, control steps, agents."""
    import os

    import numpy as np

    # sumo-rl reads SUMO_HOME at import; this process is the peer's alone
    import sumo

    os.environ["SUMO_HOME"] = sumo.SUMO_HOME
    os.environ["LIBSUMO_AS_TRACI"] = "1"  # traci is then libsumo's functions (imported before libsumo itself)
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):  # traci announces the switch to libsumo
        import traci
        from sumo_rl import SumoEnvironment

    args = list(network["sumo_args"])
    if "--begin" in args:  # sumo-rl passes begin_time itself
        k = args.index("--begin")
        del args[k : k + 2]
    extra = " ".join(args) or None
    env = SumoEnvironment(
        net_file=network["net"], route_file=network["routes"], num_seconds=int(seconds), delta_time=5, yellow_time=3,
        min_green=10, max_green=60, sumo_seed=seed, sumo_warnings=False, additional_sumo_cmd=extra, begin_time=int(network.get("begin_s", 0)),
    )  # fmt: skip
    spent = [0.0]
    original = traci.simulationStep

    def timed_step(*args):
        t = time.perf_counter()
        result = original(*args)
        spent[0] += time.perf_counter() - t
        return result

    env.reset()  # starts SUMO: loading is not timed, as for this env
    traci.simulationStep = timed_step  # what sumo-rl calls (its self.sumo is the traci module)
    rng = np.random.default_rng(seed)
    agents = list(env.ts_ids)
    t0 = time.perf_counter()
    steps, done = 0, False
    while not done:
        _obs, _rewards, dones, _info = env.step({ts: int(rng.integers(env.action_spaces(ts).n)) for ts in agents})
        done = dones["__all__"]
        steps += 1
    wall = time.perf_counter() - t0
    traci.simulationStep = original
    env.close()
    return {"wall_s": wall, "step_s": spent[0], "control_steps": steps, "agents": len(agents), "rss_mb": peak_rss_mb()}
