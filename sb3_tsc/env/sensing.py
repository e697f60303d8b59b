"""Imperfect detectors: what the sensors report instead of what is on the lanes.

Two faults, applied to each probe reading (a :class:`~sb3_tsc.env.measurement.Snapshot`) in
this order:

Missed vehicles
    Detector k does not see vehicle v while v is on k's zone when
    ``u(seed, episode seed, lane, v) < miss_rate``, u a hash uniform on [0, 1) (see
    :func:`miss_draw`). The miss is persistent: the same vehicle stays unseen for as long as it
    is in that lane's zone, as behind a badly placed detector, and is drawn afresh on the next
    lane. A missed vehicle leaves ``lane_ids``, ``lane_count`` and ``lane_halting``, so the
    zone waiting (the reward), the queues Max Pressure reads and the turning counts are those of
    the vehicles seen.
Count noise
    Each lane's count and halting count get independent Gaussian noise N(0, count_noise_sd²)
    (vehicles), are rounded to whole vehicles and clipped to ``0 <= halting <= count``; an empty
    lane may so report a phantom vehicle. ``lane_ids`` keep the vehicles seen: the noise is in
    the counts only. The noise of a reading is drawn from a generator seeded by
    (seed, episode seed, reading time), so the same seeds give the same readings, whatever was
    read before.

Misses recount the halting vehicles seen from their speeds, which :class:`SpeedProbe` keeps from
the probe's own subscription results; with perfect detectors (:func:`fit_detectors`) the env
reads with the plain probe and nothing here runs.

Network-wide truth is never touched: every vehicle's accumulated waiting (the network delay),
fuel, the loaded/inserted/running/waiting/teleport counters and SUMO's own outputs.
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
from traci import constants as tc

from sb3_tsc.env.measurement import HALTING_SPEED_MPS, NetworkProbe, Snapshot
from sb3_tsc.errors import ConfigError, check_setting_types, reject_unknown_keys


@dataclass(frozen=True)
class SensingNoise:
    """Detector faults (see the module's description).

    Parameters
    ----------
    miss_rate:
        Probability in [0, 1) that a lane's detector misses a vehicle (persistently, while the
        vehicle is in that lane's zone).
    count_noise_sd:
        Standard deviation, in vehicles, of the Gaussian noise on each lane's count and halting
        count (>= 0).
    seed:
        Seed of the misses and the noise (>= 0), combined with each episode's seed.
    """

    miss_rate: float = 0.0
    count_noise_sd: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_setting_types(self, "sensing")
        if not 0.0 <= self.miss_rate < 1.0:
            raise ConfigError(f"sensing setting miss_rate={self.miss_rate} is outside [0, 1); give the probability that a detector misses a vehicle, e.g. 0.1")
        if self.count_noise_sd < 0:
            raise ConfigError(f"sensing setting count_noise_sd={self.count_noise_sd} is negative; give a standard deviation in vehicles >= 0, e.g. 0.5")
        if self.seed < 0:
            raise ConfigError(f"sensing setting seed={self.seed} is negative; give a seed >= 0")

    @property
    def is_identity(self) -> bool:
        """True when the detectors report what is there."""
        return self.miss_rate == 0.0 and self.count_noise_sd == 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "SensingNoise":
        reject_unknown_keys({f.name for f in fields(cls)}, data, "sensing")
        return cls(**data)


def miss_key(seed: int, episode_seed: int) -> bytes:
    """The hash key of one episode's misses (``blake2b`` of ``"<seed>:<episode seed>"``)."""
    return hashlib.blake2b(f"{seed}:{episode_seed}".encode(), digest_size=32).digest()


def miss_draw(key: bytes, lane: str, vehicle: str) -> float:
    """u in [0, 1) of ``vehicle`` on sensed ``lane``: the keyed 8-byte ``blake2b`` of
    ``"<lane>\\0<vehicle>"`` read as a little-endian integer over 2**64. A hash, not a random
    stream, so that the draw of a vehicle does not depend on which others are around."""
    digest = hashlib.blake2b(f"{lane}\0{vehicle}".encode(), digest_size=8, key=key).digest()
    return int.from_bytes(digest, "little") / 2.0**64


@dataclass
class SpeedSnapshot(Snapshot):
    """A reading that also keeps every vehicle's speed, to recount the halting vehicles seen."""

    speed_mps: dict[str, float] = field(default_factory=dict)


class SpeedProbe:
    """Reads with a :class:`NetworkProbe` and keeps every vehicle's speed too
    (:class:`SpeedSnapshot`), from the same subscription results: no call to SUMO is added.

    Parameters
    ----------
    probe:
        The env's probe (its lanes, zones and subscription).
    """

    def __init__(self, probe: NetworkProbe) -> None:
        self.probe = probe
        self.lanes = probe.lanes
        self.index = probe.index

    def attach(self, api) -> None:
        self.probe.attach(api)

    def read(self) -> SpeedSnapshot:
        vehicles = self.probe.vehicles()
        snap = self.probe.read_from(vehicles)
        return SpeedSnapshot(**vars(snap), speed_mps={v: d[tc.VAR_SPEED] for v, d in vehicles.items()})


class Detectors:
    """Turns a probe reading into what imperfect detectors report.

    Parameters
    ----------
    noise:
        The faults.
    lanes:
        The probe's sensed lanes, in its order (a vehicle's miss is drawn per lane).
    """

    def __init__(self, noise: SensingNoise, lanes: list[str]) -> None:
        self.noise = noise
        self.lanes = list(lanes)
        self._key: bytes | None = None
        self._key_episode: int | None = None
        self._seen: dict[tuple[int, str], bool] = {}  # (lane index, vehicle) -> seen, this episode

    @property
    def needs_speeds(self) -> bool:
        """Misses need every vehicle's speed, to recount the halting vehicles seen."""
        return self.noise.miss_rate > 0.0

    def sense(self, snap: Snapshot, episode_seed: int) -> Snapshot:
        """The reading as the detectors report it (``snap`` itself when they are perfect).

        Parameters
        ----------
        snap:
            The probe's reading; with misses, a :class:`SpeedSnapshot`.
        episode_seed:
            Seed of the current episode (the env's ``episode_seed``).
        """
        noise = self.noise
        if noise.is_identity:
            return snap
        count, halting, ids = snap.lane_count, snap.lane_halting, snap.lane_ids
        if noise.miss_rate > 0.0:
            count, halting, ids = self._without_missed(snap, episode_seed)
        if noise.count_noise_sd > 0.0:
            count, halting = self._with_count_noise(count, halting, snap.time_s, episode_seed)
        return dataclasses.replace(snap, lane_count=count, lane_halting=halting, lane_ids=ids)

    def _without_missed(self, snap: Snapshot, episode_seed: int) -> tuple[np.ndarray, np.ndarray, list[list[str]]]:
        speed = getattr(snap, "speed_mps", None)
        if speed is None:
            raise TypeError("detector misses recount the halting vehicles seen from their speeds; read with a SpeedProbe")
        if self._key is None or self._key_episode != episode_seed:
            self._key, self._key_episode = miss_key(self.noise.seed, episode_seed), episode_seed
            self._seen = {}
        key, rate, known = self._key, self.noise.miss_rate, self._seen
        n = len(self.lanes)
        count, halting = np.zeros(n), np.zeros(n)
        ids: list[list[str]] = []
        for k, (lane, vehicles) in enumerate(zip(self.lanes, snap.lane_ids)):
            seen = []
            for v in vehicles:
                visible = known.get((k, v))
                if visible is None:  # the hash once per vehicle and lane in an episode
                    visible = known[(k, v)] = miss_draw(key, lane, v) >= rate
                if visible:
                    seen.append(v)
            ids.append(seen)
            count[k] = len(seen)
            halting[k] = sum(speed[v] < HALTING_SPEED_MPS for v in seen)  # the probe's rule
        return count, halting, ids

    def _with_count_noise(self, count: np.ndarray, halting: np.ndarray, time_s: float, episode_seed: int) -> tuple[np.ndarray, np.ndarray]:
        # milliseconds as an integer: a reading's stream is fixed by its time alone
        rng = np.random.default_rng([self.noise.seed, episode_seed, int(round(time_s * 1000.0)) % 2**63])
        draws = rng.normal(0.0, self.noise.count_noise_sd, size=(2, len(count)))
        noisy_count = np.maximum(0.0, np.rint(count + draws[0]))
        noisy_halting = np.clip(np.rint(halting + draws[1]), 0.0, noisy_count)
        return noisy_count, noisy_halting


def fit_detectors(probe: NetworkProbe, noise: SensingNoise | None, needs_speeds: bool = False) -> tuple[NetworkProbe | SpeedProbe, Detectors | None]:
    """The probe to read with and the detectors to apply (the probe, or a :class:`SpeedProbe` over it
    when ``needs_speeds``, and None when the detectors are perfect, so the reading is exactly the probe's).

    Parameters
    ----------
    probe:
        The env's probe over the sensed lanes.
    noise:
        The faults, or None.
    needs_speeds:
        The observation reads every vehicle's speed (imperfect detectors report none).
    """
    if noise is None or noise.is_identity:
        return (SpeedProbe(probe) if needs_speeds else probe), None
    if needs_speeds:
        raise ConfigError("this observation reads vehicle speeds, which imperfect detectors do not report; choose observation 'thesis' or 'pressure' with sensing")
    detectors = Detectors(noise, probe.lanes)
    return (SpeedProbe(probe) if detectors.needs_speeds else probe), detectors
