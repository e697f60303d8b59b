"""A stand-in for the real world: the scenario's network, with what a simulator gets wrong changed.

Every perturbation is named, and all are drawn from one ``seed`` (each from its own stream, so
turning one on does not change the draws of another):

Driver behaviour
    ``sigma``, ``tau_s``, ``accel_mps2``, ``decel_mps2``, ``min_gap_m``, ``speed_factor_dev``
    become SUMO's vType attributes ``sigma``, ``tau``, ``accel``, ``decel``, ``minGap`` and
    ``speedDev`` of every vehicle type, in place of the type's own value; ``None`` leaves the
    attribute as the simulator has it. With ``driver_spread`` s > 0 every type becomes a
    ``<vTypeDistribution>`` (same id, so vehicles keep referring to it) of ``driver_types``
    equally likely types; in each, every given parameter v is drawn as v * (1 + s * u), u uniform
    on [-1, 1], ``sigma`` clipped to [0, 1].
Demand
    ``od_weight_spread`` s > 0 multiplies the rate of each origin-destination pair by
    exp(N(0, s)) and renormalises, so the total demand is unchanged; ``demand_level`` then
    multiplies every rate; ``time_profile`` reshapes the schedule over the episode (see
    :data:`TIME_PROFILES`).
Sensing
    ``miss_rate`` (probability in [0, 1) that a lane's detector misses a vehicle, persistently
    while it is in that lane's zone) and ``count_noise_sd`` (Gaussian noise, in vehicles, on each
    lane's count and halting count) make the detectors imperfect. They change no SUMO input file:
    the runner hands them to the env as its ``EnvConfig.sensing``, seeded from ``seed``, and they
    apply where the env reads its sensors (observations, rewards, the queues controllers read),
    never to the network-wide metrics or SUMO's outputs.

This module holds the settings and the draws; ``demand.py`` applies them to the built-in grid and
``reality_files.py`` to a user's own route files.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any, Hashable

import numpy as np

from sb3_tsc.errors import ConfigError, check_setting_types, reject_unknown_keys

DRIVER_ATTRIBUTES = {
    "sigma": "sigma",
    "tau_s": "tau",
    "accel_mps2": "accel",
    "decel_mps2": "decel",
    "min_gap_m": "minGap",
    "speed_factor_dev": "speedDev",
}
"""Setting -> the SUMO vType attribute it sets."""
CAR_FOLLOWING_ATTRIBUTES = ("sigma", "tau", "accel", "decel")
"""The driver attributes a (deprecated) nested ``<carFollowing-*>`` element of a vType may carry."""

TIME_PROFILES = {
    "shifted": "every period's probability moves one period later, the last one wrapping to the first "
    "(demand arrives later than the schedule says)",
    "peaked": "a morning peak with the schedule's total: period k (mid-time t as a fraction of the "
    "episode) gets weight 1 + 2 * max(0, 1 - 3 * |t - 1/3|), peak three times the base a third "
    "of the way in, and the probabilities are the total shared in proportion to the weights",
}
"""Named alternatives to the schedule's own shape over the episode."""

_DRIVER_STREAM, _OD_STREAM = 1, 2  # separate random streams of the seed
_DECIMALS = 4  # drawn driver parameters are rounded, so the file, SUMO and describe() agree


@dataclass(frozen=True)
class RealityConfig:
    """What a simulator gets wrong, changed on purpose and seeded (see the module's description).

    Parameters
    ----------
    seed:
        Seed of every draw (>= 0).
    sigma, tau_s, accel_mps2, decel_mps2, min_gap_m, speed_factor_dev:
        Driver behaviour: Krauss imperfection (0..1), reaction time (s, > 0), acceleration and
        deceleration (m/s², > 0), standstill gap (m, >= 0) and the spread of the speed factor
        (>= 0). None: as the simulator has it.
    driver_spread:
        Relative spread of the given driver parameters over ``driver_types`` types, in [0, 1)
        (0: every driver alike).
    driver_types:
        Types drawn when ``driver_spread`` > 0.
    demand_level:
        Factor on every rate (> 0; 1: as the scenario has it).
    od_weight_spread:
        Standard deviation of the log of each OD pair's factor (>= 0; 0: none).
    time_profile:
        A name of :data:`TIME_PROFILES` (None: the schedule's own shape).
    miss_rate:
        Sensing: probability in [0, 1) that a detector misses a vehicle (0: none missed).
    count_noise_sd:
        Sensing: standard deviation of the noise on each lane's counts, in vehicles (>= 0).
    """

    seed: int = 0
    sigma: float | None = None
    tau_s: float | None = None
    accel_mps2: float | None = None
    decel_mps2: float | None = None
    min_gap_m: float | None = None
    speed_factor_dev: float | None = None
    driver_spread: float = 0.0
    driver_types: int = 10
    demand_level: float = 1.0
    od_weight_spread: float = 0.0
    time_profile: str | None = None
    miss_rate: float = 0.0
    count_noise_sd: float = 0.0

    def __post_init__(self) -> None:
        check_setting_types(self, "reality")
        if self.seed < 0:
            raise ConfigError(f"reality setting seed={self.seed} is negative; give a seed >= 0")
        if self.sigma is not None and not 0.0 <= self.sigma <= 1.0:
            raise ConfigError(f"reality setting sigma={self.sigma} is outside [0, 1]; give SUMO's driver imperfection, 0 (perfect) to 1")
        for name in ("tau_s", "accel_mps2", "decel_mps2", "demand_level"):
            if getattr(self, name) is not None and not getattr(self, name) > 0:
                raise ConfigError(f"reality setting {name}={getattr(self, name)} is not positive; give a value > 0")
        for name in ("min_gap_m", "speed_factor_dev", "od_weight_spread"):
            if getattr(self, name) is not None and getattr(self, name) < 0:
                raise ConfigError(f"reality setting {name}={getattr(self, name)} is negative; give a value >= 0")
        if not 0.0 <= self.driver_spread < 1.0:
            raise ConfigError(f"reality setting driver_spread={self.driver_spread} is outside [0, 1); give a relative spread such as 0.2 (1 or more would draw non-positive times)")
        if self.driver_spread > 0 and not self.driver_values():
            raise ConfigError(f"reality setting driver_spread={self.driver_spread} spreads the given driver parameters, but none is given; set e.g. tau_s = 1.0 (SUMO's default) or driver_spread = 0")
        if not 1 <= self.driver_types <= 1000:
            raise ConfigError(f"reality setting driver_types={self.driver_types} is outside 1..1000; give the number of driver types to draw, e.g. 10")
        if self.time_profile is not None and self.time_profile not in TIME_PROFILES:
            raise ConfigError(f"unknown reality time_profile '{self.time_profile}'; choose one of {', '.join(TIME_PROFILES)}, or leave it out")
        if not 0.0 <= self.miss_rate < 1.0:
            raise ConfigError(f"reality setting miss_rate={self.miss_rate} is outside [0, 1); give the probability that a detector misses a vehicle, e.g. 0.1")
        if self.count_noise_sd < 0:
            raise ConfigError(f"reality setting count_noise_sd={self.count_noise_sd} is negative; give a standard deviation in vehicles >= 0, e.g. 0.5")

    # -- what it changes --------------------------------------------------------------------------
    @property
    def is_identity(self) -> bool:
        """True when it changes nothing (the seed and ``driver_types`` alone change nothing)."""
        return (
            not self.changes_drivers and not self.changes_sensing
            and self.demand_level == 1.0 and self.od_weight_spread == 0.0 and self.time_profile is None
        )

    @property
    def changes_drivers(self) -> bool:
        return bool(self.driver_values())

    @property
    def changes_od_weights(self) -> bool:
        return self.od_weight_spread > 0.0

    @property
    def changes_sensing(self) -> bool:
        return self.miss_rate > 0.0 or self.count_noise_sd > 0.0

    def sensing_settings(self) -> dict[str, float | int] | None:
        """The detector faults as the env's sensing settings (``miss_rate``, ``count_noise_sd``,
        ``seed``), or None when the detectors are perfect."""
        if not self.changes_sensing:
            return None
        return {"miss_rate": float(self.miss_rate), "count_noise_sd": float(self.count_noise_sd), "seed": int(self.seed)}

    def driver_values(self) -> dict[str, float]:
        """SUMO attribute -> value of the driver parameters that are given."""
        return {attr: float(getattr(self, name)) for name, attr in DRIVER_ATTRIBUTES.items() if getattr(self, name) is not None}

    # -- drivers ----------------------------------------------------------------------------------
    def driver_draws(self) -> list[dict[str, float]]:
        """The driver types: one set of the given values, or ``driver_types`` drawn sets with a spread."""
        given = self.driver_values()
        if self.driver_spread == 0.0:
            return [given]
        rng = np.random.default_rng([self.seed, _DRIVER_STREAM])
        # one column per possible parameter, so giving another one leaves these draws as they were
        u = rng.uniform(-1.0, 1.0, size=(self.driver_types, len(DRIVER_ATTRIBUTES)))
        draws = []
        for row in u:
            draw = {}
            for col, attr in enumerate(DRIVER_ATTRIBUTES.values()):
                if attr in given:
                    value = given[attr] * (1.0 + self.driver_spread * float(row[col]))
                    draw[attr] = round(min(value, 1.0) if attr == "sigma" else value, _DECIMALS)
            draws.append(draw)
        return draws

    def vtype_variants(self, attrs: dict[str, str]) -> list[dict[str, str]]:
        """The attributes of a vType (``id`` among them) as the driver types this reality makes of it.

        One dict with the given values in place when there is no spread; else ``driver_types``
        dicts with ids ``<id>.<k>`` and equal ``probability``, to put in a ``<vTypeDistribution>``
        that takes the type's id.
        """
        draws = self.driver_draws()
        variants = []
        for k, draw in enumerate(draws):
            out = dict(attrs)  # the type's own attributes keep their place, new ones come last
            out.update({attr: repr(value) for attr, value in draw.items()})
            if self.driver_spread > 0.0:
                out.update(id=f"{attrs['id']}.{k}", probability="1")
            variants.append(out)
        return variants

    # -- demand -----------------------------------------------------------------------------------
    def od_factors(self, keys: list[Hashable]) -> dict[Hashable, float]:
        """exp(N(0, od_weight_spread)) for each OD pair, drawn in the order of ``keys`` (1 without a spread)."""
        if not self.changes_od_weights:
            return {key: 1.0 for key in keys}
        rng = np.random.default_rng([self.seed, _OD_STREAM])
        return {key: float(math.exp(z)) for key, z in zip(keys, rng.normal(0.0, self.od_weight_spread, size=len(keys)))}

    def scale_rates(self, rates: dict[Hashable, float]) -> dict[Hashable, float]:
        """``rates`` of OD pairs with the OD factors (total kept) and then ``demand_level`` applied."""
        if self.changes_od_weights:
            rates = renormalised(rates, self.od_factors(list(rates)))
        if self.demand_level != 1.0:
            rates = {key: r * self.demand_level for key, r in rates.items()}
        return rates

    def reshape(self, probabilities: tuple[float, ...], schedule: str) -> tuple[float, ...]:
        """The schedule's per-period probabilities in ``time_profile``'s shape (unchanged without one)."""
        p = tuple(float(x) for x in probabilities)
        if self.time_profile is None:
            return p
        n = len(p)
        if n < 2:
            raise ConfigError(f"reality time_profile '{self.time_profile}' reshapes the periods of a schedule, but schedule '{schedule}' has one; give two or more probabilities or drop time_profile")
        if self.time_profile == "shifted":
            return (p[-1],) + p[:-1]
        weights = [1.0 + 2.0 * max(0.0, 1.0 - 3.0 * abs((k + 0.5) / n - 1.0 / 3.0)) for k in range(n)]
        return tuple(sum(p) * w / sum(weights) for w in weights)

    def check_for_files(self) -> None:
        """Raise ``ConfigError`` for a perturbation that cannot apply to a user's own route files."""
        if self.time_profile is not None:
            raise ConfigError(f"reality time_profile '{self.time_profile}' reshapes the built-in grid's schedule and cannot apply to your own route files; drop time_profile, or write the shape into your flows")

    # -- saving -----------------------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """The settings and what they make: the driver types SUMO gets."""
        d = self.to_dict()
        d["identity"] = self.is_identity
        d["driver_types_drawn"] = self.driver_draws() if self.changes_drivers else []
        return d

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "RealityConfig":
        reject_unknown_keys({f.name for f in fields(cls)}, data, "reality")
        return cls(**data)


def renormalised(rates: dict[Hashable, float], factors: dict[Hashable, float]) -> dict[Hashable, float]:
    """Each rate times its factor, all rescaled so their total is the total of ``rates``.

    Parameters
    ----------
    rates:
        Rate (or expected vehicles) of each OD pair.
    factors:
        Factor of each OD pair (every key of ``rates``).
    """
    weighted = {key: r * factors[key] for key, r in rates.items()}
    total = sum(weighted.values())
    if total <= 0.0:
        return dict(rates)
    c = sum(rates.values()) / total
    return {key: w * c for key, w in weighted.items()}
