"""Imperfect detectors: missed vehicles and count noise change what the env reads from its lanes,
as described and seeded, and never the network-wide truth."""

from __future__ import annotations

import dataclasses
import hashlib
import math

import numpy as np
import pytest

from sb3_tsc.env import EnvConfig, SensingNoise
from sb3_tsc.env.measurement import NetworkProbe, Snapshot
from sb3_tsc.env.sensing import Detectors, SpeedSnapshot, fit_detectors, miss_draw, miss_key
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import EnvFactory, make_env
from sb3_tsc.runner.envs import env_config_for
from sb3_tsc.scenario import TEST_SCHEDULE, GridSpec, RealityConfig, ScenarioConfig, write_demand

LANES = ["L0", "L1"]
EPISODE_SEED = 11


def crafted(time_s: float = 42.0) -> SpeedSnapshot:
    """Four vehicles on lane L0 (a and c..d halting, b moving), two on L1 (e halting), one off the
    sensed lanes (z)."""
    speeds = {"a": 0.0, "b": 5.0, "c": 0.05, "d": 0.0, "e": 0.0, "f": 12.0, "z": 0.0}
    return SpeedSnapshot(
        time_s=time_s,
        lane_count=np.array([4.0, 2.0]),
        lane_halting=np.array([3.0, 1.0]),
        lane_ids=[["a", "b", "c", "d"], ["e", "f"]],
        accumulated_wait_s={"a": 30.0, "b": 0.0, "c": 12.0, "d": 8.0, "e": 3.0, "f": 0.0, "z": 99.0},
        fuel_mg_s=1234.5,
        loaded=20,
        inserted=9,
        running=7,
        waiting_to_enter=3,
        teleports=1,
        speed_mps=speeds,
    )


def u_by_hand(seed: int, episode_seed: int, lane: str, vehicle: str) -> float:
    """The documented miss draw, written out: keyed blake2b, 8 bytes little-endian over 2**64."""
    key = hashlib.blake2b(f"{seed}:{episode_seed}".encode(), digest_size=32).digest()
    digest = hashlib.blake2b(f"{lane}\0{vehicle}".encode(), digest_size=8, key=key).digest()
    return int.from_bytes(digest, "little") / 2**64


TRUTH_FIELDS = ("time_s", "accumulated_wait_s", "fuel_mg_s", "loaded", "inserted", "running", "waiting_to_enter", "teleports", "speed_mps")


def assert_truth_kept(sensed: Snapshot, truth: Snapshot) -> None:
    for name in TRUTH_FIELDS:
        assert getattr(sensed, name) == getattr(truth, name), name


# -- missed vehicles ---------------------------------------------------------------------------


def test_missed_vehicles_leave_the_ids_and_both_counts():
    # seed 3, episode 11: u(L0, .) = 0.778, 0.414, 0.352, 0.171 for a..d, so at 0.4 c and d are missed
    assert [round(u_by_hand(3, EPISODE_SEED, "L0", v), 3) for v in "abcd"] == [0.778, 0.414, 0.352, 0.171]
    expected_l1 = [v for v in ("e", "f") if u_by_hand(3, EPISODE_SEED, "L1", v) >= 0.4]
    truth = crafted()
    sensed = Detectors(SensingNoise(miss_rate=0.4, seed=3), LANES).sense(truth, EPISODE_SEED)
    assert sensed.lane_ids == [["a", "b"], expected_l1]
    halting_l1 = sum(truth.speed_mps[v] < 0.1 for v in expected_l1)
    assert sensed.lane_count.tolist() == [2.0, float(len(expected_l1))]
    assert sensed.lane_halting.tolist() == [1.0, float(halting_l1)]  # a halts, b moves
    assert_truth_kept(sensed, truth)
    assert truth.lane_ids[0] == ["a", "b", "c", "d"] and truth.lane_count.tolist() == [4.0, 2.0]  # the reading itself untouched


def test_a_miss_is_persistent_per_vehicle_and_lane_and_drawn_per_episode():
    key = miss_key(3, EPISODE_SEED)
    assert miss_draw(key, "L0", "c") == u_by_hand(3, EPISODE_SEED, "L0", "c")
    detectors = Detectors(SensingNoise(miss_rate=0.4, seed=3), LANES)
    first = detectors.sense(crafted(10.0), EPISODE_SEED)
    # later, c alone on L0 among newcomers: still missed; the others keep their fate too
    later = dataclasses.replace(crafted(60.0), lane_ids=[["x", "c", "a"], ["e", "f"]])
    again = detectors.sense(later, EPISODE_SEED)
    assert "c" not in again.lane_ids[0] and "a" in again.lane_ids[0]
    assert again.lane_ids[1] == first.lane_ids[1]
    # another episode, or another seed, draws afresh
    draws = {(s, e): [miss_draw(miss_key(s, e), "L0", v) for v in "abcd"] for s, e in ((3, 11), (3, 12), (4, 11))}
    assert len({tuple(d) for d in draws.values()}) == 3


def test_misses_need_the_speeds():
    plain = Snapshot(**{f.name: getattr(crafted(), f.name) for f in dataclasses.fields(Snapshot)})
    with pytest.raises(TypeError, match="SpeedProbe"):
        Detectors(SensingNoise(miss_rate=0.2), LANES).sense(plain, 1)


# -- count noise -------------------------------------------------------------------------------


def test_count_noise_is_the_documented_draw_rounded_and_clipped():
    truth = crafted(42.0)
    noise = SensingNoise(count_noise_sd=1.5, seed=5)
    sensed = Detectors(noise, LANES).sense(truth, EPISODE_SEED)
    draws = np.random.default_rng([5, EPISODE_SEED, 42000]).normal(0.0, 1.5, size=(2, 2))
    count = np.maximum(0.0, np.rint(truth.lane_count + draws[0]))
    halting = np.clip(np.rint(truth.lane_halting + draws[1]), 0.0, count)
    assert sensed.lane_count.tolist() == count.tolist() and sensed.lane_halting.tolist() == halting.tolist()
    assert sensed.lane_ids == truth.lane_ids  # the noise is in the counts only
    assert_truth_kept(sensed, truth)


def test_count_noise_repeats_with_the_seeds_and_stays_whole_and_ordered():
    noise = SensingNoise(count_noise_sd=3.0, seed=2)
    a = [Detectors(noise, LANES).sense(crafted(t), EPISODE_SEED) for t in (5.0, 10.0, 15.0)]
    # a fresh model, readings out of order: each reading's noise is fixed by the seeds and its time
    b = [Detectors(noise, LANES).sense(crafted(t), EPISODE_SEED) for t in (15.0, 10.0, 5.0)][::-1]
    assert [s.lane_count.tolist() for s in a] == [s.lane_count.tolist() for s in b]
    assert [s.lane_halting.tolist() for s in a] == [s.lane_halting.tolist() for s in b]
    other = Detectors(noise, LANES).sense(crafted(5.0), EPISODE_SEED + 1)
    many = [Detectors(noise, LANES).sense(crafted(float(t)), EPISODE_SEED) for t in range(200)]
    assert any(s.lane_count.tolist() != a[0].lane_count.tolist() for s in [other, *many])
    for s in many:
        assert np.all(s.lane_count >= 0) and np.all(s.lane_halting >= 0) and np.all(s.lane_halting <= s.lane_count)
        assert np.all(s.lane_count == np.rint(s.lane_count)) and np.all(s.lane_halting == np.rint(s.lane_halting))


def test_misses_come_before_the_noise():
    both = Detectors(SensingNoise(miss_rate=0.4, count_noise_sd=1.0, seed=3), LANES).sense(crafted(42.0), EPISODE_SEED)
    missed = Detectors(SensingNoise(miss_rate=0.4, seed=3), LANES).sense(crafted(42.0), EPISODE_SEED)
    draws = np.random.default_rng([3, EPISODE_SEED, 42000]).normal(0.0, 1.0, size=(2, 2))
    count = np.maximum(0.0, np.rint(missed.lane_count + draws[0]))
    assert both.lane_ids == missed.lane_ids and both.lane_count.tolist() == count.tolist()


# -- identity and settings ---------------------------------------------------------------------


@pytest.mark.parametrize("noise", [None, SensingNoise(), SensingNoise(seed=9)])
def test_perfect_detectors_read_exactly_the_probe(noise):
    probe = NetworkProbe(LANES, {"L0": 100.0, "L1": 100.0}, 150.0)
    same_probe, detectors = fit_detectors(probe, noise)
    assert same_probe is probe and detectors is None
    truth = crafted()
    if noise is not None:
        assert Detectors(noise, LANES).sense(truth, 1) is truth


def test_settings_validate_in_one_line_and_round_trip():
    for bad, match in (({"miss_rate": 1.0}, "miss_rate=1.0 is outside"), ({"miss_rate": -0.1}, "outside"),
                       ({"count_noise_sd": -1.0}, "count_noise_sd=-1.0 is negative"), ({"seed": -1}, "seed=-1"),
                       ({"miss_rate": "0.1"}, "not a number"), ({"count_noise_sd": math.nan}, "not a finite")):
        with pytest.raises(ConfigError, match=match) as err:
            SensingNoise(**bad)
        assert "\n" not in str(err.value) and ("give" in str(err.value) or "write" in str(err.value))
    with pytest.raises(ConfigError, match="unknown sensing setting"):
        SensingNoise.from_dict({"miss": 0.1})
    noise = SensingNoise(miss_rate=0.1, count_noise_sd=0.5, seed=4)
    assert SensingNoise.from_dict(noise.to_dict()) == noise
    # the env's settings: omitted when None (saved configurations unchanged), a dict accepted
    assert "sensing" not in EnvConfig().to_dict()
    cfg = EnvConfig.from_dict({"sensing": {"miss_rate": 0.1, "count_noise_sd": 0.5, "seed": 4}})
    assert cfg.sensing == noise and EnvConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ConfigError, match="unknown sensing setting"):
        EnvConfig.from_dict({"sensing": {"rate": 0.1}})
    with pytest.raises(ConfigError, match="not a table"):
        EnvConfig(sensing=0.1)


def test_reality_sensing_settings():
    for bad, match in (({"miss_rate": 1.5}, "reality setting miss_rate=1.5 is outside"), ({"count_noise_sd": -2.0}, "reality setting count_noise_sd=-2.0")):
        with pytest.raises(ConfigError, match=match) as err:
            RealityConfig(**bad)
        assert "\n" not in str(err.value)
    assert RealityConfig().sensing_settings() is None and RealityConfig().is_identity
    reality = RealityConfig(seed=8, miss_rate=0.2)
    assert not reality.is_identity and reality.sensing_settings() == {"miss_rate": 0.2, "count_noise_sd": 0.0, "seed": 8}
    assert RealityConfig.from_dict(reality.to_dict()) == reality


def test_sensing_changes_no_sumo_input(tmp_path):
    spec = GridSpec(rows=2, cols=2)
    plain = write_demand(spec, TEST_SCHEDULE, 400, tmp_path / "a.rou.xml")
    sensed = write_demand(spec, TEST_SCHEDULE, 400, tmp_path / "b.rou.xml", reality=RealityConfig(seed=3, miss_rate=0.3, count_noise_sd=1.0))
    assert plain.read_bytes() == sensed.read_bytes()


def test_the_factory_maps_the_reality_to_the_env_sensing():
    scenario = ScenarioConfig(rows=2, cols=2, reality={"seed": 6, "miss_rate": 0.25, "count_noise_sd": 0.5})
    expected = SensingNoise(miss_rate=0.25, count_noise_sd=0.5, seed=6)
    assert env_config_for(scenario, EnvConfig()).sensing == expected
    assert env_config_for(scenario.build(), EnvConfig()).sensing == expected  # a built scenario too
    assert env_config_for(ScenarioConfig(reality={"sigma": 0.7}), EnvConfig()) == EnvConfig()
    assert env_config_for(scenario, EnvConfig(sensing=expected)).sensing == expected
    with pytest.raises(ConfigError, match="keep one") as err:
        env_config_for(scenario, EnvConfig(sensing=SensingNoise(miss_rate=0.1)))
    assert "\n" not in str(err.value)

    class Recorder:
        def __init__(self, scenario, config, **kwargs) -> None:
            self.config = config

    assert EnvFactory(env_class=Recorder, warmup_controller=None).env(scenario, EnvConfig()).config.sensing == expected


# -- in the env ----------------------------------------------------------------------------------


def run_fixed_cycle(scenario: ScenarioConfig, seed: int = 3) -> tuple[list[np.ndarray], list[dict[str, float]], object]:
    """Observations and metrics of an episode whose lights switch every 20 s, whatever they see
    (so that the traffic is the same with and without sensing)."""
    env = make_env(scenario, EnvConfig(episode_s=300.0, warmup_s=0.0))
    try:
        obs, _ = env.reset(seed=seed)
        observations, metrics = [np.concatenate(list(obs.values()))], []
        step = 0
        while env.agents:
            step += 1
            actions = {a: (step // 4) % env.action_space(a).n for a in env.agents}
            obs, _rewards, _t, _tr, _infos = env.step(actions)
            observations.append(np.concatenate(list(obs.values())))
            metrics.append(dict(env.step_metrics))
        return observations, metrics, env.config.sensing
    finally:
        env.close()


def test_missed_vehicles_change_the_observations_not_the_network_metrics():
    plain_obs, plain_metrics, plain_sensing = run_fixed_cycle(ScenarioConfig(rows=2, cols=2))
    reality = {"seed": 1, "miss_rate": 0.3}
    obs, metrics, sensing = run_fixed_cycle(ScenarioConfig(rows=2, cols=2, reality=reality))
    again_obs, _, _ = run_fixed_cycle(ScenarioConfig(rows=2, cols=2, reality=reality))
    assert plain_sensing is None and sensing == SensingNoise(miss_rate=0.3, seed=1)  # through the factory
    assert any(not np.array_equal(a, b) for a, b in zip(plain_obs, obs))
    assert all(np.array_equal(a, b) for a, b in zip(obs, again_obs))  # same seeds, same readings
    assert metrics[-1]["departed"] > 20
    for key in ("avg_delay_s", "queue_veh", "in_network", "fuel_ml_s", "arrived"):
        assert [m[key] for m in metrics] == [m[key] for m in plain_metrics], key
