"""Trip-level delay that charges every due vehicle its whole wait, and the delay that counts the
vehicles waiting to enter: by hand on crafted outputs, then against SUMO's own pending vehicles."""

from __future__ import annotations

import gzip
import math

import numpy as np
import pytest

from sb3_tsc.env import EnvConfig
from sb3_tsc.env.network_metrics import delay_incl_entering_s
from sb3_tsc.errors import OutputError
from sb3_tsc.runner import make_env
from sb3_tsc.scenario.config import ScenarioConfig
from sb3_tsc.trips import dropped_due_times, list_tripinfos, sumo_discarded, trip_statistics

TRIPINFO = """<?xml version="1.0" encoding="UTF-8"?>
<tripinfos>
    <tripinfo id="a" depart="10.00" departDelay="5.00" arrival="100.00" duration="90.00" timeLoss="20.00">
        <emissions fuel_abs="1234.5"/>
    </tripinfo>
    <tripinfo id="b" depart="20.00" departDelay="15.00" arrival="200.00" duration="180.00" timeLoss="30.00"/>
    <tripinfo id="c" depart="50.00" departDelay="130.00" arrival="-1.00" duration="150.00" timeLoss="40.00"/>
    <tripinfo id="d" depart="-1" departDelay="61.00" arrival="-1.00" duration="-1" timeLoss="7.00"/>
</tripinfos>
"""

SUMMARY = """<summary>
    <step time="0.00" discarded="0"/>
    <step time="1.00" discarded="0"/>
    <step time="2.00" discarded="1"/>
    <step time="3.00" discarded="1"/>
    <step time="4.00" discarded="3"/>
</summary>
"""


def test_trip_statistics_charges_every_vehicle_its_whole_wait(tmp_path):
    path = tmp_path / "tripinfo.xml"
    path.write_text(TRIPINFO)
    t = trip_statistics(path, end_s=300.0, dropped_due_s=[0.0, 50.0, 100.0])
    # arrived a: 20 + 5 = 25, b: 30 + 15 = 45 -> mean 35
    assert t["trip_delay_arrived_s"] == pytest.approx(35.0)
    # 25 + 45 (arrived) + 170 (unfinished c: 40 + 130) + 61 (waiting d: its wait so far)
    # + 300 + 250 + 200 (dropped: due time to the end at 300 s) = 1051 over 7 vehicles
    assert t["trip_delay_s"] == pytest.approx(1051.0 / 7.0)
    assert (t["trips_due"], t["trips_arrived"], t["trips_unfinished"], t["trips_waiting_to_enter"], t["trips_dropped"]) == (7, 2, 1, 1, 3)
    # over 120 s to enter: c (130) and the three dropped (300, 250, 200 s)
    assert t["entry_wait_over_limit_share"] == pytest.approx(4.0 / 7.0)


def test_without_drops_the_trip_delay_is_the_mean_over_the_trip_output(tmp_path):
    path = tmp_path / "tripinfo.xml.gz"
    with gzip.open(path, "wt") as f:
        f.write(TRIPINFO)
    t = trip_statistics(path, end_s=300.0)
    assert t["trip_delay_s"] == pytest.approx((25.0 + 45.0 + 170.0 + 61.0) / 4.0)
    assert t["entry_wait_over_limit_share"] == pytest.approx(0.25)
    assert t["trips_dropped"] == 0


def test_a_dropped_vehicle_was_due_one_second_more_than_the_limit_before_its_step(tmp_path):
    path = tmp_path / "summary.xml"
    path.write_text(SUMMARY)
    assert sumo_discarded(path) == ([0.0, 1.0, 2.0, 3.0, 4.0], [0.0, 0.0, 1.0, 1.0, 3.0])
    # discarded in step 2 (one) and step 4 (two), limit 20 s: due at 2 - 21 and 4 - 21
    assert dropped_due_times(path, 20.0) == [-19.0, -17.0, -17.0]
    assert dropped_due_times(path, None) == []
    assert dropped_due_times(tmp_path / "missing.xml", 20.0) == []


def test_a_missing_unreadable_or_incomplete_trip_output_is_an_error(tmp_path):
    with pytest.raises(OutputError, match="is missing"):
        trip_statistics(tmp_path / "does_not_exist.xml", end_s=10.0)
    truncated = tmp_path / "truncated.xml"
    truncated.write_text(TRIPINFO[: len(TRIPINFO) // 2])
    with pytest.raises(OutputError, match="cannot be read"):
        trip_statistics(truncated, end_s=10.0)
    complete = tmp_path / "tripinfo.xml"
    complete.write_text(TRIPINFO)
    assert trip_statistics(complete, end_s=10.0, arrived=2)["trips_arrived"] == 2
    with pytest.raises(OutputError, match="lists 2 arrived trips but SUMO counted 6359"):
        trip_statistics(complete, end_s=10.0, arrived=6359)


def test_nothing_at_all_is_nan(tmp_path):
    empty = tmp_path / "empty.xml"
    empty.write_text("<tripinfos/>\n")
    t = trip_statistics(empty, end_s=10.0)
    assert math.isnan(t["trip_delay_s"]) and math.isnan(t["trip_delay_arrived_s"]) and math.isnan(t["entry_wait_over_limit_share"])


def test_delay_with_the_entering_vehicles_by_hand():
    # inside: 10 + 30 s over 2; waiting to enter: 3 vehicles, 60 s of waits so far -> 100 / 5
    assert delay_incl_entering_s({"a": 10.0, "b": 30.0}, 60.0, 3) == pytest.approx(20.0)
    assert delay_incl_entering_s({}, 0.0, 0) == 0.0
    assert math.isnan(delay_incl_entering_s({"a": 1.0}, math.nan, 0))


def _pending_from_outputs(tripinfo, summary, limit_s: float, end_s: float):
    """Due and leaving times (entered or dropped) of every vehicle, from SUMO's outputs alone."""
    spans = []  # (due, left): waiting to enter in the steps due <= t < left
    with gzip.open(tripinfo, "rb") as stream:
        for e in list_tripinfos(stream):
            delay = float(e.get("departDelay"))
            depart = float(e.get("depart"))
            spans.append((depart - delay, depart) if depart >= 0 else (end_s - delay, math.inf))
    times, counts = sumo_discarded(summary)
    for t, new in zip(times, np.diff([0.0, *counts])):
        spans += [(t - limit_s - 1.0, t)] * int(new)
    return spans


def test_waiting_vehicles_worked_out_from_the_outputs_are_sumos_pending_ones(tmp_path):
    """On a saturated grid with a 20 s drop limit, the vehicles waiting to enter at every control
    step, and their waits so far, are what the due times read from the outputs give."""
    limit_s = 20.0
    env = make_env(ScenarioConfig(demand="test", reading="per_origin", demand_scale=2.0), EnvConfig(episode_s=600.0, warmup_s=0.0, max_depart_delay_s=limit_s), work_dir=tmp_path, warmup_controller=None)
    env.reset(seed=3)
    steps = []
    while env.agents:
        env.step({a: 0 for a in env.agents})  # never switching: queues grow at every entrance
        api, m = env.sim.api, env.step_metrics
        pending = api.simulation.getPendingVehicles()
        acc = sum(env.snapshot.accumulated_wait_s.values())
        steps.append((m["time_s"], len(pending), m["backlog"], m["avg_delay_incl_entering_s"] * (m["in_network"] + m["backlog"]) - acc))
    end_s = steps[-1][0]
    env.close()
    spans = _pending_from_outputs(env.tripinfo_file, env.sumo_summary_file, limit_s, end_s)
    assert sum(1 for due, left in spans if math.isfinite(left) and left - due > limit_s) > 0  # some were dropped
    for time_s, n_pending, backlog, entering_wait in steps:
        # after simulationStep(t) SUMO has run the steps up to t - 1
        waiting = [time_s - due for due, left in spans if due <= time_s - 1.0 < left]
        assert (len(waiting), backlog) == (n_pending, n_pending), time_s
        assert entering_wait == pytest.approx(sum(waiting), abs=1e-6), time_s  # each waited since its due time
