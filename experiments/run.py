"""Command line of sb3-tsc.

    python experiments/run.py                      # the main job (see MAIN_JOB below)
    python experiments/run.py train --scheme s2r2l --episodes 50 --out runs/s2r2l
    python experiments/run.py train --resume runs/s2r2l
    python experiments/run.py evaluate --checkpoint runs/s2r2l --demand test
    python experiments/run.py evaluate --controller max-pressure --demand test --seconds 20000
    python experiments/run.py compare --controllers max-pressure fixed-time

The script parses arguments, builds one configuration and calls the runner; no algorithm lives
here. Bad input prints one line naming the problem and exits with code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

from sb3_tsc.errors import ConfigError  # noqa: E402

CONFIGS = Path(__file__).resolve().parent / "configs"
DEFAULT_CONFIG = CONFIGS / "thesis.toml"
# The main job: a short S2R2L training on the built-in grid, then greedy S2R2L and Max Pressure
# on the test demand. Small on purpose (a few minutes on 2 cores); it shows the pipeline, it is
# far too short to learn a good policy.
MAIN_JOB = {"episodes": 3, "train_seconds": 2000.0, "eval_seconds": 4000.0}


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


def _add_episode_args(p: argparse.ArgumentParser, default_seconds: float | None) -> None:
    e = p.add_argument_group("episode")
    help_s = f"episode length in simulated s (default {default_seconds:g})" if default_seconds else "episode length in simulated s"
    e.add_argument("--seconds", type=_positive(float), default=default_seconds, help=help_s)
    e.add_argument("--seed", type=int, default=None, help="seed (default 0)")
    e.add_argument("--demand", default=None, help="built-in grid demand schedule: train or test (default test)")
    e.add_argument("--max-green-s", type=float, default=None, help="maximum green (default 60)")
    e.add_argument("--no-progress", action="store_true", help="no progress bar")
    e.add_argument("--out", help="run folder (default runs/<command>-<time>)")
    e.add_argument("--overwrite", action="store_true", help="allow writing over a finished run in --out")


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("scenario")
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
    t = p.add_argument_group("signals and SUMO")
    t.add_argument("--warmup-s", type=float, default=300.0, help="Max Pressure warm-up before control and metrics (default 300)")
    t.add_argument("--min-green-s", type=float, default=10.0)
    t.add_argument("--yellow-s", type=float, default=3.0)
    t.add_argument("--all-red-s", type=float, default=0.0)
    t.add_argument("--control-step-s", type=float, default=5.0)
    t.add_argument(
        "--max-depart-delay-s",
        default="120",
        help="drop (and count) vehicles that cannot enter within this many s; 'none' keeps them all (default 120)",
    )
    t.add_argument("--backend", default="libsumo", help="libsumo (default) or traci")
    t.add_argument("--gui", action="store_true", help="watch in sumo-gui (uses traci)")


def _max_depart_delay(text: str) -> float | None:
    if str(text).lower() == "none":
        return None
    try:
        return float(text)
    except ValueError:
        raise ConfigError(f"--max-depart-delay-s '{text}' is not a number; give seconds or 'none'") from None


def _build(args: argparse.Namespace):
    """Scenario and env config of a controller run."""
    from sb3_tsc.env import EnvConfig, SignalTiming
    from sb3_tsc.scenario import DemandSchedule, FileScenario, GridScenario, GridSpec, schedule_by_name

    if args.net or args.sumocfg:
        scenario = FileScenario(net_file=args.net, route_files=args.routes, sumocfg=args.sumocfg)
    else:
        if args.routes:
            raise ConfigError("--routes needs --net; give the network the routes belong to")
        demand = DemandSchedule("custom", tuple(args.probabilities)) if args.probabilities else schedule_by_name(args.demand or "test")
        scenario = GridScenario(spec=GridSpec(rows=args.rows, cols=args.cols), demand=demand)
    timing = SignalTiming(
        control_step_s=args.control_step_s,
        yellow_s=args.yellow_s,
        all_red_s=args.all_red_s,
        min_green_s=args.min_green_s,
        max_green_s=60.0 if args.max_green_s is None else args.max_green_s,
    )
    config = EnvConfig(
        timing=timing,
        episode_s=args.seconds,
        warmup_s=args.warmup_s,
        max_depart_delay_s=_max_depart_delay(args.max_depart_delay_s),
        backend=args.backend,
        gui=args.gui,
        seed=0 if args.seed is None else args.seed,
    )
    return scenario, config


def _default_out(command: str) -> Path:
    return Path("runs") / f"{command}-{time.strftime('%Y%m%d-%H%M%S')}"


def _controller(name: str, args: argparse.Namespace):
    from sb3_tsc.controllers import make_controller

    if name == "fixed-time":
        return make_controller(name, cycle_s=args.cycle_s)
    if name == "random":
        return make_controller(name, seed=0 if args.seed is None else args.seed)
    return make_controller(name)


# -- commands ---------------------------------------------------------------------------------------


def cmd_evaluate(args: argparse.Namespace) -> int:
    from sb3_tsc.report import comparison_text
    from sb3_tsc.runner import evaluate_checkpoint, evaluate_controller

    if args.checkpoint:
        out = Path(args.out) if args.out else _default_out("evaluate-checkpoint")
        summary = evaluate_checkpoint(
            args.checkpoint, out, args.demand, args.seconds, args.max_green_s, args.seed, not args.no_progress, args.overwrite
        )
    else:
        if args.seconds is None:
            args.seconds = 20000.0
        scenario, config = _build(args)
        controller = _controller(args.controller, args)
        out = Path(args.out) if args.out else _default_out(f"evaluate-{args.controller}")
        summary = evaluate_controller(controller, args.controller, scenario, config, out, not args.no_progress, args.overwrite)
    print(comparison_text([summary]))
    print(f"run folder: {out}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from sb3_tsc.runner.compare import compare_controllers

    scenario, config = _build(args)
    out = Path(args.out) if args.out else _default_out("compare")
    controllers = {name: _controller(name, args) for name in args.controllers}
    compare_controllers(controllers, scenario, config, out, progress=not args.no_progress, overwrite=args.overwrite)
    return 0


def _train_config(args: argparse.Namespace):
    from sb3_tsc.runner.config import load_config

    config = load_config(args.config)
    env: dict = {}
    if args.seconds is not None:
        env["episode_s"] = args.seconds
    if args.max_green_s is not None:
        env["timing"] = {**config.env.timing.__dict__, "max_green_s": args.max_green_s}
    return config.with_overrides(
        scheme=args.scheme,
        self_weight=args.self_weight,
        learners=args.learners,
        agent_id_feature=True if args.agent_id else None,
        episodes=args.episodes,
        seed=args.seed,
        train_demand=args.demand,
        save_replay_buffers=True if args.save_replay_buffers else None,
        sim_workers=args.sim_workers,
        env=env or None,
    )


def cmd_train(args: argparse.Namespace) -> int:
    from sb3_tsc.runner.train import train

    if args.resume:
        out = Path(args.resume)
        if args.out and Path(args.out) != out:
            raise ConfigError("--resume continues the run in its own folder; drop --out")
        config = None
        if args.episodes is not None:
            from sb3_tsc.runner.config import TrainConfig

            config = TrainConfig(episodes=args.episodes)
        summaries = train(config, out, resume=True, progress=not args.no_progress)
    else:
        config = _train_config(args)
        out = Path(args.out) if args.out else _default_out(f"train-{config.scheme}")
        summaries = train(config, out, progress=not args.no_progress)
    print(f"trained {len(summaries)} episode(s); run folder: {out}")
    print(f"evaluate it:  python experiments/run.py evaluate --checkpoint {out}")
    print(f"watch it:     tensorboard --logdir {out.parent}")
    return 0


def cmd_main(args: argparse.Namespace) -> int:
    """Short S2R2L training, then S2R2L (greedy) and Max Pressure on the test demand."""
    from sb3_tsc.controllers import MaxPressure
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.metrics import atomic_write_text
    from sb3_tsc.report import comparison_csv, comparison_markdown, comparison_text
    from sb3_tsc.runner import evaluate_checkpoint, evaluate_controller
    from sb3_tsc.runner.config import load_config
    from sb3_tsc.runner.train import train
    from sb3_tsc.scenario import GridScenario, TEST_SCHEDULE

    out = Path(args.out) if args.out else _default_out("main")
    if (out / "comparison.md").exists():
        raise ConfigError(f"'{out}' already holds a finished main job; choose another --out")
    config = load_config(DEFAULT_CONFIG).with_overrides(
        scheme="s2r2l", episodes=MAIN_JOB["episodes"], seed=args.seed or 0, env={"episode_s": MAIN_JOB["train_seconds"]}
    )
    progress = not args.no_progress
    print(f"training S2R2L: {config.episodes} episodes of {config.env.episode_s:g} simulated s on the train demand", flush=True)
    train(config, out / "train", progress=progress)
    print(f"evaluating on the test demand ({MAIN_JOB['eval_seconds']:g} s): S2R2L greedy, then Max Pressure", flush=True)
    learned = evaluate_checkpoint(out / "train", out / "s2r2l", seconds=MAIN_JOB["eval_seconds"], progress=progress)
    env_cfg = EnvConfig.from_dict({**config.env.to_dict(), "episode_s": MAIN_JOB["eval_seconds"], "seed": config.seed})
    mp = evaluate_controller(MaxPressure(), "max-pressure", GridScenario(demand=TEST_SCHEDULE), env_cfg, out / "max-pressure", progress)
    summaries = [learned, mp]
    scale = (
        f"Scale: S2R2L trained {config.episodes} episodes x {config.env.episode_s:g} s (train demand), thesis "
        f"hyperparameters; both evaluated on one {MAIN_JOB['eval_seconds']:g} s test-demand episode, seed {config.seed}. "
        "Far too short to learn a good policy: this shows the pipeline."
    )
    atomic_write_text(out / "comparison.md", comparison_markdown(summaries) + "\n" + scale + "\n")
    atomic_write_text(out / "comparison.csv", comparison_csv(summaries))
    print()
    print(comparison_text(summaries))
    print(scale)
    print(f"written: {out / 'comparison.md'};  TensorBoard: tensorboard --logdir {out}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from sb3_tsc.reproduce import execute, load_plan, plan_runs, scale_from_plan
    from sb3_tsc.reproduce.backends import check_executor
    from sb3_tsc.reproduce.report import write_reports

    plan = load_plan(args.plan)
    scale = scale_from_plan(plan, args.scale)
    runs = plan_runs(args.experiments, scale, plan)
    out = Path(args.out)
    check_executor(args.executor, args.address)
    where = "Ray" if args.executor == "ray" else "local"
    print(f"{len(runs)} runs, {scale.describe()}, {args.workers or 'all'} {where} worker(s), into {out}", flush=True)
    status = execute(runs, out, CONFIGS, workers=args.workers, executor=args.executor, address=args.address)
    failed = [k for k, v in status.items() if not v.startswith(("finished", "skipped (finished)"))]
    written = write_reports(args.experiments, out, scale, plan)
    for path in written:
        print(f"written: {path}")
    if failed:
        print(f"{len(failed)} run(s) did not finish: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="run.py", description="sb3-tsc: traffic-signal control on SUMO")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    mj = sub.add_parser("main", help="the main job: short S2R2L training, then S2R2L vs Max Pressure on the test demand")
    mj.add_argument("--seed", type=int, default=0)
    mj.add_argument("--out", help="folder (default runs/main-<time>)")
    mj.add_argument("--no-progress", action="store_true")
    mj.set_defaults(func=cmd_main)

    tr = sub.add_parser("train", help="train learners (one per agent, or shared) on the built-in grid")
    tr.add_argument("--config", default=str(DEFAULT_CONFIG), help="TOML configuration (default experiments/configs/thesis.toml)")
    tr.add_argument("--scheme", help="idql, s2rl or s2r2l (default from the config: s2r2l)")
    tr.add_argument("--self-weight", type=float, help="S2R2L weight n of the agent's own reward (default 2)")
    tr.add_argument("--learners", help="independent (default) or shared")
    tr.add_argument("--agent-id", action="store_true", help="shared learners: append a one-hot agent id")
    tr.add_argument("--episodes", type=_positive(int), help="training episodes (default 50)")
    tr.add_argument("--save-replay-buffers", action="store_true", help="checkpoint the replay buffers too (large)")
    tr.add_argument("--sim-workers", type=_positive(int), help="simulation processes feeding the learners, K episodes at a time (default 1)")
    tr.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its last complete episode")
    _add_episode_args(tr, default_seconds=None)
    tr.set_defaults(func=cmd_train)

    ev = sub.add_parser("evaluate", help="one recorded episode of a controller or of trained learners")
    ev.add_argument("--controller", default="max-pressure", help="max-pressure (default), fixed-time or random")
    ev.add_argument("--checkpoint", metavar="DIR", help="evaluate the trained learners of a training run (greedy)")
    ev.add_argument("--cycle-s", type=_positive(float), default=60.0, help="fixed-time cycle length (default 60)")
    _add_episode_args(ev, default_seconds=None)
    _add_scenario_args(ev)
    ev.set_defaults(func=cmd_evaluate)

    rp = sub.add_parser("reproduce", help="the experiments of thesis section 5.6 (skips runs already finished)")
    rp.add_argument("experiments", nargs="+", choices=["weights", "training", "testing", "sensitivity", "tsne", "all"])
    rp.add_argument("--scale", default="reduced", help="quick, reduced (default) or paper")
    rp.add_argument("--out", default="results", help="results root (default results/)")
    rp.add_argument("--workers", type=_positive(int), help="parallel runs (default: one per core, or the Ray cluster's CPUs)")
    rp.add_argument("--executor", choices=["local", "ray"], default="local", help="local processes (default) or a Ray cluster")
    rp.add_argument("--address", help="Ray cluster address for --executor ray (default: start a local Ray instance)")
    rp.add_argument("--plan", default=str(CONFIGS / "reproduce.toml"), help="experiment plan (default experiments/configs/reproduce.toml)")
    rp.set_defaults(func=cmd_reproduce)

    cp = sub.add_parser("compare", help="several controllers on the same scenario, tabulated")
    cp.add_argument("--controllers", nargs="+", default=["max-pressure", "fixed-time"], help="controllers to compare")
    cp.add_argument("--cycle-s", type=_positive(float), default=60.0, help="fixed-time cycle length (default 60)")
    _add_episode_args(cp, default_seconds=4000.0)
    _add_scenario_args(cp)
    cp.set_defaults(func=cmd_compare)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = make_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = ["main", *argv]  # the main job, optionally with its options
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
