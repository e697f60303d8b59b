"""The benchmark's command-line options; every number is checked when parsed, in one line (exit
code 2), before any measurement runs."""

from __future__ import annotations

import argparse
import functools
import math
from typing import Callable

from sb3_tsc.benchmark.networks import NETWORK_KEYS
from sb3_tsc.benchmark.settings import CONFIGS
from sb3_tsc.scenario.benchmark_maps import RESCO_MAPS

DESCRIPTION = "Where the wall time goes, how far the env is from SUMO's own speed, and what parallel processes buy."
SECTIONS = ("modes", "scaling", "memory", "parallel", "cluster", "training", "zones", "race")


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line."""

    def error(self, message: str) -> None:  # one line, exit code 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


@functools.cache
def shortest_episode_s() -> tuple[float, str]:
    """The shortest episode every run of the benchmark accepts, and why: the warm-up plus one
    control step of the env defaults (sweep, scaling) and of the thesis configuration (training)."""
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner.config import load_config

    env = max((EnvConfig(), load_config(CONFIGS / "thesis.toml").env), key=lambda e: e.warmup_s + e.timing.control_step_s)
    return env.warmup_s + env.timing.control_step_s, f"a {env.warmup_s:g} s warm-up and one {env.timing.control_step_s:g} s control step"


def memory_episode_s() -> tuple[float, str]:
    """The shortest episode of the memory section: its env samples resident memory every 1000
    simulated s, and growth needs two samples."""
    low, why = shortest_episode_s()
    return max(low, 2000.0), "memory is sampled every 1000 simulated s and growth needs two samples"


def episode_seconds(example: float, shortest: Callable[[], tuple[float, str]] = shortest_episode_s) -> Callable[[str], float]:
    """argparse type: an episode length in simulated s, finite and at least ``shortest()``."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number; give simulated seconds such as {example:g}") from None
        if not math.isfinite(value):  # NaN passes every comparison; an infinite episode never ends
            raise argparse.ArgumentTypeError(f"{text} is not a finite number; give simulated seconds such as {example:g}")
        if value <= 0:
            raise argparse.ArgumentTypeError(f"{text} is not positive; give simulated seconds such as {example:g}")
        low, why = shortest()
        if value < low:
            raise argparse.ArgumentTypeError(f"{text} s is too short ({why}); give at least {low:g} s, e.g. {example:g}")
        return value

    return parse


def whole_number(low: int, high: int | None = None, hint: str = "", multiple_of: int = 1) -> Callable[[str], int]:
    """argparse type: a whole number from ``low`` to ``high`` (no upper bound when None), a
    multiple of ``multiple_of``; ``hint`` says what to give."""
    hint = hint or (f"{low} or more" if high is None else f"{low} to {high}")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a whole number; give {hint}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{text} is below {low}; give {hint}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"{text} is above {high}; give {hint}")
        if value % multiple_of:
            raise argparse.ArgumentTypeError(f"{text} is not a multiple of {multiple_of}; give {hint}")
        return value

    return parse


def grid_side(text: str) -> int:
    """argparse type: a side of the scaling section's square grids, within the built-in grid's limits."""
    from sb3_tsc.scenario.grid import MAX_GRID_SIDE

    return whole_number(1, MAX_GRID_SIDE, f"a grid side from 1 to {MAX_GRID_SIDE}")(text)


def add_modes_options(p: argparse.ArgumentParser) -> None:
    """The modes and instructions sections' options: the peer, the counting and the networks."""
    p.add_argument("--peer", choices=["sumo-rl"], help="also run the peer env side by side (pip install -e '.[peer]')")
    p.add_argument("--instructions", action="store_true", help="also count the modes section's runs in instructions (needs valgrind)")
    chosen = f"networks of the modes and instructions sections (default all: {' '.join(NETWORK_KEYS)}; the RESCO maps with --peer only)"
    p.add_argument("--networks", nargs="+", choices=list(NETWORK_KEYS), default=list(NETWORK_KEYS), metavar="NET", help=chosen)
    p.add_argument(
        "--peer-pairs",
        type=whole_number(1, 20, "1 to 20 pairs"),
        default=3,
        help="with --peer: pairs of runs (this env's, the peer's, in turn) whose median ratio is quoted (default 3)",
    )


def make_parser() -> argparse.ArgumentParser:
    """The benchmark's options; every number is checked here, before any measurement runs."""
    p = OneLineParser(prog="bench.py", description=DESCRIPTION)
    p.add_argument("--seconds", type=episode_seconds(3600), default=3600.0, help="episode length of the modes section (default 3600)")
    p.add_argument("--seed", type=whole_number(0, 2**32 - 1, f"a seed from 0 to {2**32 - 1}"), default=0)
    p.add_argument("--skip", nargs="*", default=[], choices=SECTIONS, help="sections to leave out")
    add_modes_options(p)
    p.add_argument("--scaling", type=grid_side, nargs="*", default=[2, 4, 8, 12], metavar="N", help="grid sizes (default 2 4 8 12)")
    p.add_argument(
        "--scaling-seconds", type=episode_seconds(1500), default=1500.0, help="episode length of the scaling runs (default 1500)"
    )
    p.add_argument(
        "--memory-seconds",
        type=episode_seconds(20000, memory_episode_s),
        default=20000.0,
        help="training episode with full buffers, and the env alone (default 20000: the thesis's)",
    )
    p.add_argument(
        "--sweep-runs", type=whole_number(1, hint="1 or more runs"), default=4, help="runs in the sweep of the parallel section (default 4)"
    )
    p.add_argument("--sweep-seconds", type=episode_seconds(1800), default=1800.0, help="episode length of each sweep run (default 1800)")
    p.add_argument(
        "--train-episodes",
        type=whole_number(2, hint="an even number of episodes (2 workers train 2 at a time)", multiple_of=2),
        default=2,
        help="training episodes for K = 1 vs 2, even (default 2)",
    )
    p.add_argument("--train-seconds", type=episode_seconds(1800), default=1800.0, help="their length (default 1800)")
    p.add_argument(
        "--training-seconds",
        type=episode_seconds(20000),
        default=20000.0,
        help="episode length of the training section's thesis-grid trainings (default 20000: the thesis's)",
    )
    p.add_argument(
        "--training-episodes",
        type=whole_number(1, 50, "1 to 50 episodes"),
        default=2,
        help="their episodes; the last is timed (default 2: the first fills the replay buffers)",
    )
    p.add_argument(
        "--training-maps",
        nargs="*",
        choices=list(RESCO_MAPS),
        default=list(RESCO_MAPS),
        metavar="MAP",
        help="benchmark maps of the training and zones sections, fetched at first use (default: all 8; none: the thesis grid only)",
    )
    p.add_argument("--zones-seconds", type=episode_seconds(1800), default=1800.0, help="episode length of the zones section (default 1800)")
    p.add_argument("--race-seconds", type=episode_seconds(20000), default=20000.0, help="episode length of the race section's thesis-grid training (default 20000)")
    p.add_argument("--race-episodes", type=whole_number(1, 100, "1 to 100 episodes"), default=20, help="its episodes at most (default 20)")
    p.add_argument("--race-every", type=whole_number(1, 100, "1 to 100 episodes"), default=2, help="validate every so many episodes (default 2)")
    p.add_argument(
        "--race-maps", nargs="*", choices=list(RESCO_MAPS), default=[], metavar="MAP", help="benchmark maps of the race section (default none: the thesis grid only)"
    )
    return p
