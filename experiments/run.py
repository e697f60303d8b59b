"""Command line of sb3-tsc.

    python experiments/run.py                      # the main job: Max Pressure vs fixed time
    python experiments/run.py compare [options]    # the same, with options
    python experiments/run.py evaluate --controller max-pressure --demand test --seconds 20000

Bad input prints one line naming the problem and exits with code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

from sb3_tsc.errors import ConfigError  # noqa: E402

MAIN_JOB_SECONDS = 4000.0


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit code 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive(kind: type):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
        if value <= 0:
            raise argparse.ArgumentTypeError(f"{text} is not positive; give a value > 0")
        return value

    return parse


def _add_scenario_args(p: argparse.ArgumentParser, default_seconds: float) -> None:
    g = p.add_argument_group("scenario")
    g.add_argument("--demand", default="test", help="built-in grid demand schedule: train or test (default test)")
    g.add_argument(
        "--probabilities",
        type=float,
        nargs="+",
        metavar="P",
        help="your own schedule for the built-in grid: per-second release probability of every OD pair, "
        "one value per period of equal length (overrides --demand)",
    )
    g.add_argument("--rows", type=_positive(int), default=4, help="built-in grid rows (default 4)")
    g.add_argument("--cols", type=_positive(int), default=4, help="built-in grid columns (default 4)")
    g.add_argument("--net", help="your own SUMO network (.net.xml) instead of the built-in grid")
    g.add_argument("--routes", nargs="+", default=[], help="route/trip files for --net")
    g.add_argument("--sumocfg", help="a SUMO configuration instead of --net/--routes")
    e = p.add_argument_group("episode")
    e.add_argument("--seconds", type=_positive(float), default=default_seconds, help=f"episode length in simulated s (default {default_seconds:g})")
    e.add_argument("--warmup-s", type=float, default=300.0, help="Max Pressure warm-up before control and metrics (default 300)")
    e.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    e.add_argument("--min-green-s", type=float, default=10.0)
    e.add_argument("--max-green-s", type=float, default=60.0)
    e.add_argument("--yellow-s", type=float, default=3.0)
    e.add_argument("--all-red-s", type=float, default=0.0)
    e.add_argument("--control-step-s", type=float, default=5.0)
    e.add_argument(
        "--max-depart-delay-s",
        default="120",
        help="drop (and count) vehicles that cannot enter within this many s; 'none' keeps them all (default 120)",
    )
    e.add_argument("--backend", default="libsumo", help="libsumo (default) or traci")
    e.add_argument("--gui", action="store_true", help="watch in sumo-gui (uses traci)")
    o = p.add_argument_group("output")
    o.add_argument("--out", help="run folder (default runs/<command>-<time>)")
    o.add_argument("--overwrite", action="store_true", help="allow writing over a finished run in --out")
    o.add_argument("--no-progress", action="store_true", help="no progress bar")


def _build(args: argparse.Namespace):
    from sb3_tsc.env import EnvConfig, SignalTiming
    from sb3_tsc.scenario import DemandSchedule, FileScenario, GridScenario, GridSpec, schedule_by_name

    if args.net or args.sumocfg:
        scenario = FileScenario(net_file=args.net, route_files=args.routes, sumocfg=args.sumocfg)
    else:
        if args.routes:
            raise ConfigError("--routes needs --net; give the network the routes belong to")
        if args.probabilities:
            demand = DemandSchedule("custom", tuple(args.probabilities))
        else:
            demand = schedule_by_name(args.demand)
        scenario = GridScenario(spec=GridSpec(rows=args.rows, cols=args.cols), demand=demand)
    mdd = args.max_depart_delay_s
    if str(mdd).lower() == "none":
        mdd = None
    else:
        try:
            mdd = float(mdd)
        except ValueError:
            raise ConfigError(f"--max-depart-delay-s '{mdd}' is not a number; give seconds or 'none'") from None
    timing = SignalTiming(
        control_step_s=args.control_step_s,
        yellow_s=args.yellow_s,
        all_red_s=args.all_red_s,
        min_green_s=args.min_green_s,
        max_green_s=args.max_green_s,
    )
    config = EnvConfig(
        timing=timing,
        episode_s=args.seconds,
        warmup_s=args.warmup_s,
        max_depart_delay_s=mdd,
        backend=args.backend,
        gui=args.gui,
        seed=args.seed,
    )
    return scenario, config


def _default_out(command: str) -> Path:
    return Path("runs") / f"{command}-{time.strftime('%Y%m%d-%H%M%S')}"


def cmd_evaluate(args: argparse.Namespace) -> int:
    from sb3_tsc.controllers import make_controller
    from sb3_tsc.report import comparison_text
    from sb3_tsc.runner import evaluate_controller

    kwargs = {"cycle_s": args.cycle_s} if args.controller == "fixed-time" else {}
    if args.controller == "random":
        kwargs = {"seed": args.seed}
    controller = make_controller(args.controller, **kwargs)
    scenario, config = _build(args)
    out = Path(args.out) if args.out else _default_out(f"evaluate-{args.controller}")
    summary = evaluate_controller(controller, args.controller, scenario, config, out, not args.no_progress, args.overwrite)
    print(comparison_text([summary]))
    print(f"run folder: {out}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from sb3_tsc.controllers import make_controller
    from sb3_tsc.runner.compare import compare_controllers

    scenario, config = _build(args)
    out = Path(args.out) if args.out else _default_out("compare")
    controllers = {}
    for name in args.controllers:
        kwargs = {"cycle_s": args.cycle_s} if name == "fixed-time" else ({"seed": args.seed} if name == "random" else {})
        controllers[name] = make_controller(name, **kwargs)
    compare_controllers(controllers, scenario, config, out, progress=not args.no_progress, overwrite=args.overwrite)
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="run.py", description="sb3-tsc: traffic-signal control on SUMO")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    ev = sub.add_parser("evaluate", help="run one episode of a controller and write its metrics")
    ev.add_argument("--controller", default="max-pressure", help="max-pressure (default), fixed-time or random")
    ev.add_argument("--cycle-s", type=_positive(float), default=60.0, help="fixed-time cycle length (default 60)")
    _add_scenario_args(ev, default_seconds=20000.0)
    ev.set_defaults(func=cmd_evaluate)

    cp = sub.add_parser("compare", help="run several controllers on the same scenario and tabulate them")
    cp.add_argument("--controllers", nargs="+", default=["max-pressure", "fixed-time"], help="controllers to compare")
    cp.add_argument("--cycle-s", type=_positive(float), default=60.0, help="fixed-time cycle length (default 60)")
    _add_scenario_args(cp, default_seconds=MAIN_JOB_SECONDS)
    cp.set_defaults(func=cmd_compare)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = make_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = ["compare", *argv]  # the main job, optionally with compare's options
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"run.py: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("run.py: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
