"""Domain randomisation: every episode simulates another draw of the reality perturbations.

Training over many slightly different simulators is the usual way to make a policy robust to a
simulator's errors. :class:`RealityRanges` names, for settings of
:class:`~sb3_tsc.scenario.reality.RealityConfig`, a range each episode draws from (uniform) and
settings it keeps fixed; the episode's seed seeds the draw, so an episode can be simulated again.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from sb3_tsc.errors import ConfigError
from sb3_tsc.scenario.reality import RealityConfig

_DRAW_STREAM = 3  # apart from the reality's own streams
# sensing is the env's, set once per run; it is not redrawn per episode
_NOT_DRAWN = {"seed", "miss_rate", "count_noise_sd"}


def _drawable() -> set[str]:
    return {f.name for f in fields(RealityConfig) if f.name not in _NOT_DRAWN and f.name not in ("time_profile", "driver_types")}


@dataclass(frozen=True)
class RealityRanges:
    """Which reality settings each episode draws, from which range, and which stay fixed.

    Parameters
    ----------
    ranges:
        Setting -> ``(low, high)``, drawn uniformly per episode (e.g. ``tau_s = [0.8, 1.6]``).
    fixed:
        Settings every draw keeps (e.g. ``driver_spread = 0.2``).
    """

    ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    fixed: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        drawable = _drawable()
        ranges: dict[str, tuple[float, float]] = {}
        for name, bounds in self.ranges.items():
            if name not in drawable:
                raise ConfigError(f"randomise setting '{name}' cannot be drawn per episode; choose among {', '.join(sorted(drawable))}")
            if not (isinstance(bounds, (list, tuple)) and len(bounds) == 2 and all(isinstance(b, numbers.Real) and not isinstance(b, bool) for b in bounds)):
                raise ConfigError(f"randomise setting {name}={bounds!r} is not a range; give [low, high]")
            low, high = float(bounds[0]), float(bounds[1])
            if low > high:
                raise ConfigError(f"randomise setting {name}=[{low:g}, {high:g}] has low above high; give [low, high]")
            ranges[name] = (low, high)
        if not ranges:
            raise ConfigError("randomise names no setting to draw; give ranges such as tau_s = [0.8, 1.6]")
        if "seed" in self.fixed:
            raise ConfigError("randomise cannot fix the seed: each episode's seed seeds its draw; drop seed")
        overlap = set(ranges) & set(self.fixed)
        if overlap:
            raise ConfigError(f"randomise setting(s) {', '.join(sorted(overlap))} are both drawn and fixed; keep one")
        object.__setattr__(self, "ranges", ranges)
        object.__setattr__(self, "fixed", dict(self.fixed))
        for corner in (0, 1):  # both ends of every range must make a valid reality
            RealityConfig.from_dict({**self.fixed, **{name: bounds[corner] for name, bounds in ranges.items()}})

    def draw(self, seed: int) -> RealityConfig:
        """The reality of the episode with seed ``seed``."""
        rng = np.random.default_rng([int(seed), _DRAW_STREAM])
        values = {name: float(rng.uniform(low, high)) for name, (low, high) in self.ranges.items()}
        return RealityConfig.from_dict({"seed": int(seed), **self.fixed, **values})

    def to_dict(self) -> dict[str, Any]:
        return {**self.fixed, **{name: list(bounds) for name, bounds in self.ranges.items()}}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "RealityRanges":
        """Settings given as ``[low, high]`` are drawn; the others are fixed."""
        if not isinstance(data, dict):
            raise ConfigError(f"randomise={data!r} is not a table; give settings such as tau_s = [0.8, 1.6]")
        ranges = {k: v for k, v in data.items() if isinstance(v, (list, tuple))}
        fixed = {k: v for k, v in data.items() if k not in ranges}
        return cls(ranges=ranges, fixed=fixed)
