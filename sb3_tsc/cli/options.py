"""The command line's options: argument types, option groups, and the run configurations they describe.

Defaults shown in ``--help`` come from the run configurations themselves: argparse defaults are
None, so an option not given leaves the configuration's value.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from sb3_tsc.controllers import WARMUP_CONTROLLERS
from sb3_tsc.env import EnvConfig, SignalTiming
from sb3_tsc.env.actions import ACTIONS
from sb3_tsc.env.actions import SYNONYMS as ACTION_SYNONYMS
from sb3_tsc.env.observations import OBSERVATIONS
from sb3_tsc.env.rewards import REWARDS
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner.config import ScenarioConfig, TrainConfig, merged
from sb3_tsc.scenario.benchmark_maps import RESCO_MAPS, benchmark_map
from sb3_tsc.runner.eval_config import EvalConfig

ENV, TIMING, SCENARIO, EVAL = EnvConfig(), SignalTiming(), ScenarioConfig(), EvalConfig()


class OneLineParser(argparse.ArgumentParser):
    """A parser whose errors are one line (exit code 2), with no usage dump."""

    def error(self, message: str) -> None:
        self.exit(2, f"{self.prog}: error: {message}\n")


def cycle_length(text: str) -> float | str:
    """A fixed-time cycle: seconds, or ``program`` for each light's own."""
    return "program" if text == "program" else positive(float)(text)


def positive(kind: type):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
        if value <= 0:
            raise argparse.ArgumentTypeError(f"{text} is not positive; give a value > 0")
        return value

    return parse


def add_episode_args(p: argparse.ArgumentParser, default_seconds: str, default_demand: str = SCENARIO.demand, overwrite: bool = True) -> None:
    e = p.add_argument_group("episode")
    e.add_argument("--seconds", type=positive(float), help=f"episode length in simulated s (default {default_seconds})")
    e.add_argument("--seed", type=int, help=f"seed (default {ENV.seed})")
    e.add_argument("--demand", help=f"built-in grid demand schedule: train or test (default {default_demand})")
    e.add_argument("--max-green-s", type=float, help=f"maximum green (default {TIMING.max_green_s:g})")
    e.add_argument("--no-progress", action="store_true", help="no progress bar")
    e.add_argument("--out", help="run folder (default runs/<command>-<time>)")
    if overwrite:  # trainings are continued (--resume), never replaced
        e.add_argument("--overwrite", action="store_true", help="replace a finished run (or one of another kind) in --out; the old one comes back if the new run fails")


def add_scenario_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("scenario")
    g.add_argument(
        "--probabilities",
        type=float,
        nargs="+",
        metavar="P",
        help="your own schedule for the built-in grid: per-second release probability of every OD pair, "
        "one value per period of equal length (overrides --demand)",
    )
    g.add_argument("--reading", help="read the grid's schedule per_pair (each OD pair p/s) or per_origin (each origin p/s) (default: the schedule's)")
    g.add_argument("--demand-scale", type=positive(float), help="multiply the grid's schedule by this factor (default 1)")
    g.add_argument("--rows", type=positive(int), help=f"built-in grid rows (default {SCENARIO.rows})")
    g.add_argument("--cols", type=positive(int), help=f"built-in grid columns (default {SCENARIO.cols})")
    g.add_argument("--net", help="your own SUMO network (.net.xml) instead of the built-in grid")
    g.add_argument("--routes", nargs="+", help="route/trip files for --net")
    g.add_argument("--sumocfg", help="a SUMO configuration instead of --net/--routes")
    g.add_argument(
        "--map",
        choices=list(RESCO_MAPS),
        metavar="NAME",
        help=f"one of the field's benchmark maps (RESCO's: {', '.join(RESCO_MAPS)}), fetched at first use, run under its protocol "
        "(its control step and yellow, its hour, no warm-up, no drops; options given here override it)",
    )
    g.add_argument("--reality", metavar="TOML", help="a stand-in for the real network: a TOML file of reality settings (drivers, demand, detectors; see docs/your-own-network.md)")
    t = p.add_argument_group("signals and SUMO")
    t.add_argument("--warmup-s", type=float, help=f"warm-up before control and metrics (default {ENV.warmup_s:g})")
    t.add_argument(
        "--warmup-controller",
        choices=list(WARMUP_CONTROLLERS),
        metavar="NAME",
        help=f"who runs the warm-up: {', '.join(WARMUP_CONTROLLERS)} (default: {ENV.warmup_controller} on the built-in grid, "
        "as the thesis; sumo-static, the network's own program, on --net/--sumocfg)",
    )
    t.add_argument("--min-green-s", type=float, help=f"(default {TIMING.min_green_s:g})")
    t.add_argument("--yellow-s", type=float, help=f"yellow of every light (default: each light's program's, else {TIMING.yellow_s:g})")
    t.add_argument("--all-red-s", type=float, help=f"all-red of every light (default: each light's program's, else {TIMING.all_red_s:g})")
    t.add_argument("--control-step-s", type=float, help=f"(default {TIMING.control_step_s:g})")
    t.add_argument(
        "--max-depart-delay-s",
        help=f"drop (and charge to the episode's end) vehicles that cannot enter within this many s; 'none' keeps them all waiting (default none)",
    )
    t.add_argument("--backend", help=f"libsumo or traci (default {ENV.backend})")
    t.add_argument("--gui", action="store_true", help="watch in sumo-gui (uses traci)")


def max_depart_delay(text: str) -> float | None:
    if str(text).lower() == "none":
        return None
    try:
        return float(text)
    except ValueError:
        raise ConfigError(f"--max-depart-delay-s '{text}' is not a number; give seconds or 'none'") from None


def given(**values: Any) -> dict[str, Any]:
    return {k: v for k, v in values.items() if v is not None}


def env_changes(args: argparse.Namespace) -> dict[str, Any]:
    """The environment settings given on the command line (the seed aside), as changes to a configuration."""
    changes = given(episode_s=args.seconds)
    timing = given(max_green_s=args.max_green_s)
    if hasattr(args, "warmup_s"):  # commands with the signal options
        changes.update(given(warmup_s=args.warmup_s, backend=args.backend, gui=args.gui or None, warmup_controller=args.warmup_controller))
        if args.warmup_controller is None and (args.net or args.sumocfg):
            changes["warmup_controller"] = "sumo-static"  # your own network warms up under its own program
        if args.max_depart_delay_s is not None:
            changes["max_depart_delay_s"] = max_depart_delay(args.max_depart_delay_s)
        timing.update(
            given(control_step_s=args.control_step_s, yellow_s=args.yellow_s, all_red_s=args.all_red_s, min_green_s=args.min_green_s)
        )
        if args.yellow_s is not None or args.all_red_s is not None:  # given: instead of the programs' own
            changes["clearance_from_program"] = False
    if timing:
        changes["timing"] = timing
    return changes


def scenario_options(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario options given on the command line (grid options with your own files are refused)."""
    if args.net or args.sumocfg or args.map:
        grid = [f"--{k}" for k in ("rows", "cols", "demand") if getattr(args, k) is not None]
        if grid:
            raise ConfigError(f"{', '.join(grid)} apply to the built-in grid, not to --net/--sumocfg/--map; drop them")
    return given(
        rows=args.rows,
        cols=args.cols,
        demand=args.demand,
        probabilities=args.probabilities,
        reading=args.reading,
        demand_scale=args.demand_scale,
        net=args.net,
        routes=args.routes,
        sumocfg=args.sumocfg,
        benchmark_map=args.map,
        reality=settings_file(args.reality, "reality"),
        randomise=settings_file(getattr(args, "randomise", None), "randomise"),
    )


def map_protocol(args: argparse.Namespace) -> dict[str, Any]:
    """The env settings of ``--map``'s protocol (none without ``--map``); options given override them."""
    return benchmark_map(args.map).env_settings() if getattr(args, "map", None) else {}


def settings_file(path: str | None, table: str) -> dict[str, Any] | None:
    """The settings of a TOML file: its ``[table]``, or the whole file (None when no file is given)."""
    import tomllib

    if path is None:
        return None
    file = Path(path)
    if not file.is_file():
        raise ConfigError(f"--{table} file '{path}' does not exist; give a TOML file of {table} settings")
    try:
        data = tomllib.loads(file.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--{table} file '{path}' is not valid TOML ({' '.join(str(exc).split())})") from None
    return data.get(table, data)


def scenario_horizon(scenario: ScenarioConfig, args: argparse.Namespace) -> float | None:
    """The episode length your own files give (their .sumocfg's end, else their last departure),
    said in one line; None when --seconds is given or the files give none."""
    found = scenario.horizon() if args.seconds is None else None
    if found is None:
        return None
    seconds, source = found
    print(f"episode: {seconds:g} s, {source} (give --seconds for another length)", flush=True)
    return seconds


def eval_config(args: argparse.Namespace, **defaults: Any) -> EvalConfig:
    """The evaluation the options describe (a rule-based controller on a scenario)."""
    scenario = ScenarioConfig(**scenario_options(args))
    horizon = scenario_horizon(scenario, args)
    if horizon is not None:
        defaults = {**defaults, "episode_s": horizon}
    env = EnvConfig.from_dict(merged(merged(defaults, map_protocol(args)), {**env_changes(args), **given(seed=args.seed)}))
    cycle = {} if args.cycle_s is None else {"cycle_s": None if args.cycle_s == "program" else args.cycle_s}
    return EvalConfig(env=env, scenario=scenario, **given(controller=getattr(args, "controller", None)), **cycle)


def default_out(command: str) -> Path:
    return Path("runs") / f"{command}-{time.strftime('%Y%m%d-%H%M%S')}"


def add_mdp_args(p: argparse.ArgumentParser, train: TrainConfig) -> None:
    m = p.add_argument_group("MDP (saved with the run; evaluate --checkpoint and --resume use the run's)")
    m.add_argument("--observation", help=f"what agents observe: {', '.join(OBSERVATIONS)} (default from --config; thesis.toml: {train.env.observation})")
    m.add_argument("--reward", help=f"what agents are rewarded for: {', '.join(REWARDS)} (default from --config; thesis.toml: {train.env.reward})")
    m.add_argument("--actions", help=f"what agents choose: {', '.join([*ACTIONS, *ACTION_SYNONYMS])} (one per green phase of the light's program; default {train.env.actions})")
