"""The scaling section: square grids under Max Pressure at the 4 x 4 test demand per entrance,
their cost per simulated second and per agent."""

from __future__ import annotations

import time

from sb3_tsc.benchmark.timing import in_child, peak_rss_mb, time_sumo_steps


def pairs_per_origin(n: int) -> float:
    """Permitted OD pairs per origin on an n x n grid: (3 n^2 + n) pairs over 2 n origins."""
    return (3 * n * n + n) / (2 * n)


def grid_under_max_pressure(n: int, seconds: float, seed: int) -> dict[str, float]:
    """Child process: an n x n grid at the 4 x 4 test demand per entrance, under Max Pressure."""
    from sb3_tsc.controllers import MaxPressure
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner import make_env
    from sb3_tsc.scenario import TEST_LITERAL, DemandSchedule, GridScenario, GridSpec

    timers = time_sumo_steps()
    scale = pairs_per_origin(4) / pairs_per_origin(n)
    demand = DemandSchedule(f"test-per-entrance-{n}x{n}", tuple(p * scale for p in TEST_LITERAL.probabilities))
    env = make_env(GridScenario(spec=GridSpec(rows=n, cols=n), demand=demand), EnvConfig(episode_s=seconds, seed=seed), tripinfo=False)
    controller = MaxPressure()
    t0 = time.perf_counter()
    env.reset(seed=seed)
    while env.agents:
        env.step(controller.act(env))
    wall = time.perf_counter() - t0 - sum(t.start_s for t in timers)
    agents = len(env.possible_agents)
    env.close()
    return {"agents": agents, "wall_s": wall, "step_s": sum(t.step_s for t in timers), "rss_mb": peak_rss_mb()}


def section_scaling(sizes: list[int], seconds: float, seed: int) -> None:
    """Print the scaling section: one row per grid size."""
    print(f"\n== scaling: Max Pressure, {seconds:g} s episodes, 4 x 4 test demand per entrance, seed {seed}")
    print("   grid  agents  sim s/wall s  ms per sim s  us per sim s per agent  in SUMO step  peak RSS")
    for n in sizes:
        r = in_child(grid_under_max_pressure, n, seconds, seed)
        per_s = 1000 * r["wall_s"] / seconds
        print(
            f"{n:>4}x{n:<3}{r['agents']:>6}  {seconds / r['wall_s']:>12.0f}  {per_s:>12.2f}  {1000 * per_s / r['agents']:>22.0f}"
            f"  {100 * r['step_s'] / r['wall_s']:>11.1f} %  {r['rss_mb']:>6.0f} MB",
            flush=True,
        )
