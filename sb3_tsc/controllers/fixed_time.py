"""Fixed-time control: every stage in turn for an equal share of the cycle."""

from __future__ import annotations

from typing import Any

from sb3_tsc.errors import ConfigError


class FixedTime:
    """Equal splits of a fixed cycle.

    Parameters
    ----------
    cycle_s:
        Cycle length; each of a light's k stages runs ``cycle_s / k`` seconds, transition
        included, rounded up to whole control steps and kept within the min/max green.
    """

    def __init__(self, cycle_s: float = 60.0) -> None:
        if cycle_s <= 0:
            raise ConfigError(f"cycle_s={cycle_s} is not positive; give a cycle length > 0 s")
        self.cycle_s = cycle_s

    def reset(self, env: Any) -> None:
        return None

    def act(self, env: Any) -> dict[str, int]:
        timing = env.config.timing
        requests = {}
        for agent, timer in env.timers.items():
            split = self.cycle_s / timer.n_stages
            split = min(max(split, timing.min_green_s), timing.max_green_s)
            done = timer.elapsed_s + 1e-9 >= split
            requests[agent] = (timer.stage + 1) % timer.n_stages if done else timer.stage
        return requests
