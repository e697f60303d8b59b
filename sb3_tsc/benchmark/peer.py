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


def env_waiting_memory_s(network: dict[str, Any], seconds: float, seed: int) -> int:
    """The waiting-time memory SUMO keeps for this env's episode (``--waiting-time-memory``): a
    vehicle's accumulated waiting over its whole trip, which SUMO's step pays for."""
    from sb3_tsc.benchmark.settings import env_config
    from sb3_tsc.env.simulation import episode_options

    args = episode_options(env_config(network, seconds, seed), seed, None, None)
    return int(args[args.index("--waiting-time-memory") + 1])


def run_peer(network: dict[str, Any], seconds: float, seed: int, same_sumo: bool = True) -> dict[str, float]:
    """sumo-rl's ``SumoEnvironment`` (its gym dict interface, libsumo) with random actions under the
    same timing rules: wall s, SUMO step s, control steps, agents.

    ``same_sumo``: SUMO's options as this env's, so that both simulate the same work: the
    only one that differs is the waiting-time memory (sumo-rl's default 1000 s); False keeps the
    peer's own default."""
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
    if not traci.isLibsumo():  # traci was imported before: the peer would pay TraCI's sockets
        raise RuntimeError("the peer's process imported traci before LIBSUMO_AS_TRACI was set; import traci lazily in the benchmark")

    args = list(network["sumo_args"])
    if "--begin" in args:  # sumo-rl passes begin_time itself
        k = args.index("--begin")
        del args[k : k + 2]
    extra = " ".join(args) or None
    memory = {"waiting_time_memory": env_waiting_memory_s(network, seconds, seed)} if same_sumo else {}
    env = SumoEnvironment(
        net_file=network["net"], route_file=network["routes"], num_seconds=int(seconds), delta_time=5, yellow_time=3,
        min_green=10, max_green=60, sumo_seed=seed, sumo_warnings=False, additional_sumo_cmd=extra, begin_time=int(network.get("begin_s", 0)), **memory,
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
