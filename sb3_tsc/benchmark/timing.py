"""Timing SUMO's step inside a run, reading this process's memory, and one measurement per fresh process."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import time
from pathlib import Path
from typing import Any, Callable


class RecordingTrafficLights:
    """Forwards to SUMO's ``trafficlight`` domain and logs every signal change asked for (state,
    program and phase), to be replayed in the same order."""

    RECORDED = ("setRedYellowGreenState", "setProgram", "setPhase")

    def __init__(self, domain, ops: list | None) -> None:
        self._domain = domain
        self._ops = ops

    def __getattr__(self, name):
        method = getattr(self._domain, name)
        if self._ops is None or name not in self.RECORDED:
            return method
        ops = self._ops

        def recorded(*args):
            ops.append((name, *args))
            return method(*args)

        return recorded


class TimedApi:
    """Forwards to the SUMO API, adds up the wall time of ``simulationStep`` calls and (when
    ``ops`` is a list) logs the steps and signal states, for a replay in bare SUMO."""

    def __init__(self, api, start_s: float = 0.0, ops: list | None = None) -> None:
        self._api = api
        self.step_s = 0.0
        self.start_s = start_s  # loading the network and routes
        self.ops = ops
        self.trafficlight = RecordingTrafficLights(api.trafficlight, ops)

    def simulationStep(self, *args):
        if self.ops is not None:
            self.ops.append(("step", *args))
        t = time.perf_counter()
        result = self._api.simulationStep(*args)
        self.step_s += time.perf_counter() - t
        return result

    def __getattr__(self, name):
        return getattr(self._api, name)


def time_sumo_steps(record: bool = False) -> list[TimedApi]:
    """From now on, every simulation this process starts has its ``simulationStep`` timed (and,
    with ``record``, its steps and signal states logged in ``TimedApi.ops``)."""
    from sb3_tsc.env.simulation import Simulation

    timers: list[TimedApi] = []
    original = Simulation.start

    def timed_start(self, args):
        t = time.perf_counter()
        api = original(self, args)
        self.api = TimedApi(api, time.perf_counter() - t, [] if record else None)
        self.api.command_args = list(args)
        timers.append(self.api)
        return self.api

    Simulation.start = timed_start
    return timers


def time_env_steps() -> list[float]:
    """From now on, every training episode of this process has the wall time of its env stack
    (SUMO and every wrapper, without the learners: its reset with any warm-up, and its steps)
    summed: one entry per episode, in order."""
    from sb3_tsc.runner import simulations

    per_episode: list[float] = []
    step, reset = simulations.stack_step, simulations.stack_reset

    def timed_reset(stack, episode):
        t = time.perf_counter()
        out = reset(stack, episode)
        per_episode.append(time.perf_counter() - t)
        return out

    def timed_step(stack, actions):
        t = time.perf_counter()
        out = step(stack, actions)
        per_episode[-1] += time.perf_counter() - t
        return out

    simulations.stack_step, simulations.stack_reset = timed_step, timed_reset
    return per_episode


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, MB."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def current_rss_mb() -> float:
    """Resident memory of this process now (Linux), MB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return float(line.split()[1]) / 1024.0
    return float("nan")


def in_child(fn: Callable[..., Any], *args: Any) -> Any:
    """Run ``fn(*args)`` in a fresh spawned process and return its result."""
    # not a multiprocessing.Pool: its daemonic workers could not start simulation workers
    with cf.ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as pool:
        return pool.submit(fn, *args).result()
