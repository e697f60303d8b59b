"""Fixed-time control: every stage in turn, with the splits of the network's own program."""

from __future__ import annotations

from typing import Any

from sb3_tsc.errors import ConfigError


class FixedTime:
    """A fixed cycle split among a light's stages as its program splits it.

    Parameters
    ----------
    cycle_s:
        Cycle length; ``None`` takes each light's program cycle. Each stage gets the share of the
        cycle its program gives it (green plus the clearance after it; equal shares where the
        program gives none), transition included, kept within the min/max green and ended at the
        first control step past it.
    """

    def __init__(self, cycle_s: float | None = 60.0) -> None:
        if cycle_s is not None and not cycle_s > 0:
            raise ConfigError(f"cycle_s={cycle_s} is not positive; give a cycle length > 0 s")
        self.cycle_s = cycle_s
        self._splits_s: dict[str, list[float]] = {}

    def reset(self, env: Any) -> None:
        timing = env.config.timing
        self._splits_s = {}
        for agent, spec in env.lights.items():
            shares = list(spec.program_stage_s) if sum(spec.program_stage_s) > 0 else [1.0] * spec.n_stages
            cycle_s = sum(shares) if self.cycle_s is None else self.cycle_s
            splits = [cycle_s * share / sum(shares) for share in shares]
            self._splits_s[agent] = [min(max(split, timing.min_green_s), timing.max_green_s) for split in splits]

    def act(self, env: Any) -> dict[str, int]:
        requests = {}
        for agent, timer in env.timers.items():
            done = timer.elapsed_s + 1e-9 >= self._splits_s[agent][timer.stage]
            requests[agent] = (timer.stage + 1) % timer.n_stages if done else timer.stage
        return requests
