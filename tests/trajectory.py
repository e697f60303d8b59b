"""Record what an env episode gives, step by step, to compare two implementations of the env.

``record`` runs an episode of the env under a fixed action rule and returns arrays of every
agent's observation and reward, every network metric, every edge queue and every measured
turning share, one row per control step. ``SCENARIOS`` are the episodes the stored recording
(``data/trajectories.npz``) holds; ``python tests/trajectory.py`` writes it again.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data" / "trajectories.npz"
SPIDER = ["--spider", "--spider.arm-number", "5", "--spider.circle-number", "2", "--spider.space-radius", "60", "--default.lanenumber", "2",
          "--default-junction-type", "traffic_light", "--tls.guess", "true", "--no-turnarounds", "true"]  # fmt: skip
RANDOM = ["--rand", "--rand.iterations", "40", "--rand.min-distance", "40", "--default.lanenumber", "2", "--tls.guess", "true", "--seed", "7"]


def scenarios(folder: Path) -> dict:
    """name -> (scenario, EnvConfig, controller name), the networks made in ``folder``."""
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner.config import ScenarioConfig
    from sb3_tsc.scenario import FileScenario
    from sb3_tsc.scenario.generated import generate_network, random_trips

    # recorded at the grid's earlier demand level and with a 120 s drop limit: those runs name them
    grid = ScenarioConfig(demand="test", reading="per_origin", demand_scale=2.0)
    out = {"grid-max-pressure": (grid, EnvConfig(episode_s=900.0, warmup_s=300.0, seed=3, max_depart_delay_s=120.0), "max-pressure")}
    for name, options, period in (("spider", SPIDER, 1.0), ("random", RANDOM, 1.5)):
        net = generate_network(folder / f"{name}.net.xml", options)
        trips = random_trips(net, folder / f"{name}.rou.xml", 900.0, period, seed=1)
        for controller in ("max-pressure", "random"):
            out[f"{name}-{controller}"] = (FileScenario(net_file=net, route_files=[trips]), EnvConfig(episode_s=900.0, warmup_s=200.0, seed=4, max_depart_delay_s=120.0), controller)
    return out


def record(scenario, config, controller_name: str, work_dir: Path) -> dict[str, np.ndarray]:
    from sb3_tsc.controllers import make_controller
    from sb3_tsc.runner import make_env

    env = make_env(scenario, config, work_dir=work_dir, tripinfo=False)
    controller = make_controller(controller_name, **({"seed": 5} if controller_name == "random" else {}))
    rows: dict[str, list] = {"obs": [], "reward": [], "metrics": [], "edges": [], "turns": []}
    try:
        obs, _ = env.reset(seed=config.seed)
        controller.reset(env)
        agents = sorted(env.possible_agents)
        while env.agents:
            obs, rewards, *_ = env.step(controller.act(env))
            rows["obs"].append(np.concatenate([obs[a] for a in agents]).astype(np.float64))
            rows["reward"].append([rewards[a] for a in agents])
            # without a trip output the env does not read the entering vehicles' waits (NaN)
            names = [k for k in sorted(env.step_metrics) if k != "avg_delay_incl_entering_s"]
            rows["metrics"].append([env.step_metrics[k] for k in names])
            rows["edges"].append([env.edge_queues[e] for e in sorted(env.edge_queues)])
            edges = sorted({e for s in env.lights.values() for e in s.incoming_edges})
            rows["turns"].append([share for e in edges for _m, share in sorted(env.turn_proportions(e).items())])
    finally:
        env.close()
    arrays = {k: np.array(v, dtype=np.float64) for k, v in rows.items()}
    arrays["metric_names"] = np.array(names)
    return arrays


def main() -> int:
    import tempfile

    arrays = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (scenario, config, controller) in scenarios(Path(tmp)).items():
            for key, value in record(scenario, config, controller, Path(tmp) / name).items():
                if key != "metric_names":
                    arrays[f"{name}/{key}"] = value
            print(name, {k: v.shape for k, v in arrays.items() if k.startswith(name)}, flush=True)
    from importlib.metadata import version

    arrays["versions"] = np.array(json.dumps({"eclipse-sumo": version("eclipse-sumo")}))
    DATA.parent.mkdir(exist_ok=True)
    np.savez_compressed(DATA, **arrays)
    print(f"wrote {DATA} ({DATA.stat().st_size / 1e3:.0f} kB)", file=sys.stderr)
    return 0


def same(a: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> bool:
    """Equal shapes, NaN where the other has NaN, and within ``tol`` (absolute and relative) elsewhere."""
    if a.shape != b.shape:
        return False
    nan = np.isnan(a)
    if not np.array_equal(nan, np.isnan(b)):
        return False
    return bool(np.all(np.abs(a[~nan] - b[~nan]) <= tol * np.maximum(1.0, np.abs(a[~nan]))))


if __name__ == "__main__":
    raise SystemExit(main())
