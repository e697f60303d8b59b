"""The instructions section (``--instructions``): the modes section's side-by-side runs counted in
machine instructions under valgrind's cachegrind, a figure that does not move with the machine's
speed the way wall time does on a shared machine.

Each count is that of a fresh process running one measurement of the modes section for the whole
episode, less that of the same process run for one control step (start-up, imports and SUMO's
loading of the network), so that only the episode's steps are counted, as the wall times are.
Instructions are not time: memory stalls and cache misses are not counted, so the ratios here
stand beside the modes section's timed ratios, not in their place.

With the peer, the read floor is counted too: bare SUMO replaying the env's own random run (its
steps and signal changes) and reading the env's vehicle subscription after every step, the work
of any env that reads every vehicle that way before its own Python. The peer's count over it is
the most such an env could be ahead of the peer. So is the taking: the least Python the thesis's
per-vehicle reward needs with those results (a dict of every vehicle's accumulated waiting, a
lookup of every vehicle's lane, and for the vehicles on sensed lanes their waiting on entering
looked up and kept), counted over the recorded results of the same replay; the peer's count over
the floor and the taking together is the most a Python env computing that reward could be ahead.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import pickle
import re
import shutil
import subprocess
import sys
import tempfile
from itertools import compress
from operator import itemgetter
from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.modes import PEER_SPEEDUP

COUNTED = [("sumo", "SUMO alone"), ("random", "env, random"), ("sumo-rl", "sumo-rl, random")]
"""(modes-section mode, column) of the counted runs."""
FLOOR = "read-floor"  # the read floor's column (not a modes-section mode: see count_read_floor)
TAKING = "taking"  # the taking's column (see count_taking)
ONE_STEP_S = 5.0  # the side-by-side rules' control step: the length of the start-up run
_REFS = re.compile(r"I\s+refs:\s+([\d,]+)")
_CHILD = "import json, sys; from sb3_tsc.benchmark.modes import measure_mode; measure_mode(*json.loads(sys.argv[1]))"
_REPLAY_CHILD = (
    "import pickle, sys; from sb3_tsc.benchmark.runs import run_replay; "
    "ops, args = pickle.loads(open(sys.argv[1], 'rb').read()); run_replay(ops[: int(sys.argv[2])], args, subscribed=True)"
)
_TAKING_CHILD = "import sys; from sb3_tsc.benchmark.instructions import take_recorded; take_recorded(sys.argv[1], int(sys.argv[2]))"


def valgrind() -> str:
    """The valgrind on the PATH (the section's one requirement beyond the toolkit)."""
    found = shutil.which("valgrind")
    if found is None:
        raise SystemExit("--instructions needs valgrind on the PATH (Debian: apt install valgrind)")
    return found


def count_process(mode: str, network: dict[str, Any], seconds: float, seed: int, work: str) -> int:
    """Instructions of one fresh process running ``mode`` on ``network`` for ``seconds``."""
    return _counted(mode, [_CHILD, json.dumps([mode, network, seconds, seed, work])])


def _counted(what: str, child: list[str]) -> int:
    """Instructions of one fresh Python process ``python -c child[0] child[1:]`` under cachegrind."""
    command = [valgrind(), "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null", sys.executable, "-c"]
    done = subprocess.run([*command, *child], capture_output=True, text=True)
    found = _REFS.findall(done.stderr)
    if done.returncode != 0 or not found:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"the counted run of {what} failed (exit {done.returncode}): {last}")
    return int(found[-1].replace(",", ""))


def count_read_floor(network: dict[str, Any], seconds: float, seed: int, work: str) -> int:
    """Instructions of the read floor's episode: the env's random run recorded (not counted), then
    its replay reading the subscription, less the same replay's first control step."""
    from sb3_tsc.benchmark.modes import measure_mode
    from sb3_tsc.benchmark.timing import in_child

    ops, command_args = in_child(measure_mode, "random", network, seconds, seed, f"{work}/recorded")["replay"]
    recording = Path(work) / "replay.pkl"
    recording.parent.mkdir(parents=True, exist_ok=True)
    recording.write_bytes(pickle.dumps((ops, command_args)))
    first_step = next(k for k, op in enumerate(ops) if op[0] == "step") + 1
    whole, start = ((_counted, "the read floor", [_REPLAY_CHILD, str(recording), str(n)]) for n in (len(ops), first_step))
    return _whole_less_start(whole, start)


def count_taking(recording: Path, network: dict[str, Any], seconds: float, seed: int) -> int:
    """Instructions of taking every step's subscription results (:func:`take_every_vehicle`): the
    results of the read floor's replay of ``recording`` kept (not counted), then taken in a fresh
    process, less the same process taking none."""
    from sb3_tsc.benchmark.timing import in_child

    results = recording.with_name("results.pkl")
    steps = in_child(keep_results, str(recording), network, seconds, seed, str(results))
    whole, start = ((_counted, "the taking", [_TAKING_CHILD, str(results), str(n)]) for n in (steps, 0))
    return _whole_less_start(whole, start)


def keep_results(recording: str, network: dict[str, Any], seconds: float, seed: int, results: str) -> int:
    """Child process: replay ``recording`` reading the subscription; write each step's results and
    the lanes of the env's agents' zones to ``results``; return the steps."""
    from sb3_tsc.benchmark.runs import run_replay
    from sb3_tsc.benchmark.settings import env_config
    from sb3_tsc.env.measurement import NetworkProbe
    from sb3_tsc.env.topology import read_traffic_lights

    ops, command_args = pickle.loads(Path(recording).read_bytes())
    kept: list = []
    run_replay(ops, command_args, subscribed=True, kept=kept)
    config = env_config(network, seconds, seed)
    lights = read_traffic_lights(network["net"], config.program_id, config.detection_range_m)
    probe = NetworkProbe.for_lights(lights, config.detection_range_m)
    incoming = {probe.index[lane] for spec in lights.values() for lane in spec.incoming_lanes}
    # the lanes of the agents' zones (the reward's): incoming lanes and the stretches upstream of them
    sensed = {lane: zones for lane, zones in probe.zones_of_lane.items() if any(k in incoming for k, _start in zones)}
    Path(results).write_bytes(pickle.dumps((kept, sensed)))
    return len(kept)


def take_every_vehicle(vehicles: dict[str, dict[int, Any]], sensed: dict[str, Any], entered: dict[str, float]) -> tuple[dict[str, float], list, dict[str, float]]:
    """The least Python the thesis's per-vehicle reward needs with one step's subscription results
    ``vehicles``: each vehicle's accumulated waiting keyed by its id, its lane looked up in
    ``sensed`` (lane -> its zones), and for each vehicle on a sensed lane its waiting on entering
    looked up in the previous step's ``entered`` and kept for the next step (its waiting now if
    it was not there): (waits, zones, the next step's ``entered``)."""
    # not imported with the module: a peer's process imports traci only once it is told to be libsumo
    from traci import constants as tc

    values = vehicles.values()
    waits = dict(zip(vehicles, map(itemgetter(tc.VAR_ACCUMULATED_WAITING_TIME), values)))
    zones = list(map(sensed.get, map(itemgetter(tc.VAR_LANE_ID), values)))
    inside = list(compress(vehicles, zones))
    return waits, zones, dict(zip(inside, map(entered.get, inside, compress(waits.values(), zones))))


def take_recorded(results: str, steps: int) -> None:
    """Counted child: take the first ``steps`` of the kept results (:func:`keep_results`)."""
    kept, sensed = pickle.loads(Path(results).read_bytes())
    entered: dict[str, float] = {}
    for vehicles in kept[:steps]:
        _waits, _zones, entered = take_every_vehicle(vehicles, sensed, entered)


def count_episode(mode: str, network: dict[str, Any], seconds: float, seed: int, work: str) -> int:
    """Instructions of the episode's steps: the whole episode's process less the one-step one's."""
    whole = (count_process, mode, network, seconds, seed, f"{work}/whole")
    return _whole_less_start(whole, (count_process, mode, network, ONE_STEP_S, seed, f"{work}/start"))


def _whole_less_start(whole: tuple, start: tuple) -> int:
    """The count ``whole[0](*whole[1:])`` less ``start[0](*start[1:])``, both counted at once."""
    with cf.ThreadPoolExecutor(2) as pool:  # each count runs in its own process: two at once on 2 cores
        counts = [pool.submit(*call) for call in (whole, start)]
        return counts[0].result() - counts[1].result()


def section_instructions(networks: dict[str, dict[str, Any]], seconds: float, seed: int, peer: bool) -> None:
    """Print the instructions section: per network, the counted runs in billions of instructions
    and, with the peer, this env's lead over it (the peer's count over this env's)."""
    counted = [c for c in COUNTED if peer or c[0] != "sumo-rl"] + ([(FLOOR, "read floor"), (TAKING, "taking")] if peer else [])
    print(f"\n== instructions: {seconds:g} s episodes, seed {seed}, the modes section's rules; billions of instructions")
    print("   (valgrind's cachegrind, each run less the same process over one control step); not time: memory stalls are not counted")
    if peer:
        print("   read floor: bare SUMO replaying the env's random run and reading its vehicle subscription after every step;")
        print("   the peer over it is the most any env reading every vehicle that way could be ahead of the peer;")
        print("   taking: the least Python the per-vehicle waiting reward needs with those results (every vehicle's waiting by id,")
        print("   its lane looked up, the sensed ones' waiting on entering looked up and kept); the peer over floor and taking is")
        print("   the most a Python env computing that reward could be ahead")
    header = "".join(f"{label:>17}" for _, label in counted)
    print(f"{'network':<44}{header}{'env / SUMO':>12}  {'the peer over this env (over the floor; over floor and taking)' if peer else ''}")
    with tempfile.TemporaryDirectory() as work:
        for k, (name, network) in enumerate(networks.items()):
            counts = {mode: count_episode(mode, network, seconds, seed, f"{work}/{k}/{mode}") for mode, _ in counted if mode not in (FLOOR, TAKING)}
            if peer:
                counts[FLOOR] = count_read_floor(network, seconds, seed, f"{work}/{k}/{FLOOR}")
                counts[TAKING] = count_taking(Path(f"{work}/{k}/{FLOOR}/replay.pkl"), network, seconds, seed)
            cells = "".join(f"{counts[mode] / 1e9:>17.2f}" for mode, _ in counted)
            verdict = ""
            if peer:
                lead, most = counts["sumo-rl"] / counts["random"], counts["sumo-rl"] / counts[FLOOR]
                most_taking = counts["sumo-rl"] / (counts[FLOOR] + counts[TAKING])
                met = "met" if lead >= PEER_SPEEDUP else ("MISSED, the target is below the floor" if most_taking < PEER_SPEEDUP else "MISSED")
                verdict = f"{lead:.2f}x ({most:.2f}x; {most_taking:.2f}x) (>= {PEER_SPEEDUP:g}x {met})"
            print(f"{name[:43]:<44}{cells}{counts['random'] / counts['sumo']:>11.2f}x  {verdict}", flush=True)
