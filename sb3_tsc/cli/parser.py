"""The parser of every command, and the entry point that turns every error into one line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sb3_tsc.cli.commands import DEFAULT_CONFIG_NAME, cmd_compare, cmd_evaluate, cmd_main, cmd_reproduce, cmd_train
from sb3_tsc.cli.options import EVAL, ENV, OneLineParser, add_episode_args, add_mdp_args, add_scenario_args, cycle_length, positive
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner.config import TrainConfig, load_config
from sb3_tsc.runner.eval_config import DEFAULT_COMPARE_SECONDS


def make_parser(configs: Path) -> argparse.ArgumentParser:
    """The parser of every command; ``configs`` is the folder of the run configurations and plans."""
    default_config = configs / DEFAULT_CONFIG_NAME
    train = load_config(default_config)  # train's defaults are the default configuration file's
    parser = OneLineParser(prog="run.py", description="sb3-tsc: traffic-signal control on SUMO", epilog="Errors are one line (exit code 2); add --debug anywhere for the full traceback.")
    parser.set_defaults(configs=configs)
    sub = parser.add_subparsers(dest="command", parser_class=OneLineParser)

    mj = sub.add_parser("main", help="the main job: short S2R2L training, then S2R2L vs Max Pressure on the test demand")
    mj.add_argument("--seed", type=int, default=0, help="seed of the training and of the test episode (default 0)")
    mj.add_argument("--out", help="folder (default runs/main-<time>)")
    mj.add_argument("--no-progress", action="store_true", help="no progress bars (one line per episode still)")
    mj.set_defaults(func=cmd_main)

    add_train_parser(sub, default_config, train)

    ev = sub.add_parser("evaluate", help="one recorded episode of a controller or of trained learners")
    ev.add_argument(
        "--controller",
        help=f"max-pressure (thesis equations 5.1-5.3, on edges), max-pressure-lane (on lanes; the stronger benchmark with turn lanes), "
        "fixed-time, random, or the network's own programs run by SUMO: sumo-static, sumo-actuated, sumo-delay "
        f"(default {EVAL.controller})",
    )
    ev.add_argument("--checkpoint", metavar="DIR", help="evaluate the trained learners of a training run (greedy)")
    ev.add_argument("--cycle-s", type=cycle_length, help=f"fixed-time cycle length in s, or 'program' for each light's own (default {EVAL.cycle_s:g}; the splits are the program's)")
    add_episode_args(ev, default_seconds=f"{ENV.episode_s:g}; with --checkpoint the run's")
    add_scenario_args(ev)
    ev.set_defaults(func=cmd_evaluate)

    rp = sub.add_parser("reproduce", help="the experiments of thesis section 5.6, sim2real (chapter 6), RESCO's benchmark maps (resco) and the choice of their learner configuration (resco-search); skips runs already finished")
    rp.add_argument("experiments", nargs="+", choices=["calibration", "weights", "training", "testing", "sensitivity", "tsne", "networks", "all", "search", "fullscale", "sim2real", "resco", "resco-search"])
    rp.add_argument("--scale", default="reduced", help="quick, reduced (default) or paper")
    rp.add_argument("--out", default="results", help="results root (default results/)")
    rp.add_argument("--workers", type=positive(int), help="parallel runs (default: one per core, or the Ray cluster's CPUs)")
    rp.add_argument("--executor", choices=["local", "ray"], default="local", help="local processes (default) or a Ray cluster")
    rp.add_argument("--address", help="Ray cluster address for --executor ray (default: start a local Ray instance)")
    rp.add_argument("--plan", default=str(configs / "reproduce.toml"), help="experiment plan (default experiments/configs/reproduce.toml)")
    rp.add_argument("--net", help="run every experiment on your own network (.net.xml) instead of the built-in grid; choose another --out")
    rp.add_argument("--routes", nargs="+", help="route/trip files for --net")
    rp.add_argument("--sumocfg", help="run every experiment on your own .sumocfg instead of the built-in grid; choose another --out")
    rp.add_argument("--reading", choices=["per_pair", "per_origin"], help="read the grid's schedules this way instead of the plan's [scenario]; choose another --out")
    rp.add_argument("--demand-scale", type=positive(float), help="scale the grid's schedules by this factor instead of the plan's [scenario]; choose another --out")
    rp.set_defaults(func=cmd_reproduce)

    cp = sub.add_parser("compare", help="several controllers on the same scenario, tabulated")
    cp.add_argument("--controllers", nargs="+", default=["max-pressure", "fixed-time"], help="controllers to compare")
    cp.add_argument("--cycle-s", type=cycle_length, help=f"fixed-time cycle length in s, or 'program' for each light's own (default {EVAL.cycle_s:g}; the splits are the program's)")
    add_episode_args(cp, default_seconds=f"{DEFAULT_COMPARE_SECONDS:g}")
    add_scenario_args(cp)
    cp.set_defaults(func=cmd_compare)
    return parser


def add_train_parser(sub: argparse._SubParsersAction, default_config: Path, train: TrainConfig) -> None:
    """The ``train`` command's options; ``train`` is the default configuration, for the help texts."""
    tr = sub.add_parser("train", help="train learners (one per agent, or shared) on the built-in grid or your own network (--net/--sumocfg)")
    tr.add_argument("--config", default=str(default_config), help="TOML configuration (default experiments/configs/thesis.toml)")
    tr.add_argument("--scheme", help=f"idql, s2rl or s2r2l (default from --config; thesis.toml: {train.scheme})")
    tr.add_argument("--self-weight", type=float, help=f"S2R2L weight n of the agent's own reward (default from --config; thesis.toml: {train.self_weight:g})")
    tr.add_argument("--learners", help=f"independent or shared (default from --config; thesis.toml: {train.learners})")
    tr.add_argument("--agent-id", action="store_true", help="shared learners: append a one-hot agent id")
    tr.add_argument("--episodes", type=positive(int), help=f"training episodes (default from --config; thesis.toml: {train.episodes})")
    tr.add_argument("--save-replay-buffers", action="store_true", help="checkpoint the replay buffers too (large)")
    tr.add_argument("--sim-workers", type=positive(int), help=f"simulation processes feeding the learners, K episodes at a time (default from --config; thesis.toml: {train.sim_workers})")
    tr.add_argument(
        "--validation-every",
        type=int,
        metavar="K",
        help=f"a greedy validation episode on the train demand every K episodes, the best learners kept in best/ (default from --config; thesis.toml: {train.validation_every}; 0 never)",
    )
    add_mdp_args(tr, train)
    tr.add_argument("--randomise", metavar="TOML", help="domain randomisation: a TOML file of reality ranges, e.g. tau_s = [0.8, 1.6]; each training episode draws its own")
    tr.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its last complete episode")
    add_episode_args(tr, default_seconds=f"from --config; thesis.toml: {train.env.episode_s:g}", default_demand=f"from --config; thesis.toml: {train.train_demand}", overwrite=False)
    add_scenario_args(tr)
    tr.set_defaults(func=cmd_train)


def main(argv: list[str] | None, configs: Path) -> int:
    """Run the command ``argv`` names (default: the process's arguments; none: the main job); return the exit code."""
    parser = make_parser(configs)
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = ["main", *argv]  # the main job, optionally with its options
    debug = "--debug" in argv  # anywhere on the line: the full traceback instead of one line
    argv = [a for a in argv if a != "--debug"]
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("run.py: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if debug:
            raise
        print(f"run.py: error: {one_line_error(exc)}", file=sys.stderr)
        return 2 if isinstance(exc, (ConfigError, OSError)) else 1


def one_line_error(exc: BaseException) -> str:
    """What the user reads: a setting, scenario, checkpoint, SUMO, output or worker error as it is;
    a file the system refused with its path; anything else as an internal error."""
    text = " ".join(str(exc).split())
    if isinstance(exc, ConfigError):
        return text
    if isinstance(exc, OSError):
        where = f" '{exc.filename}'" if exc.filename else ""
        return f"cannot use{where}: {exc.strerror or text}; check the path, its permissions and the free disk space"
    return f"internal error {type(exc).__name__}: {text or 'no message'}; rerun with --debug for the traceback and report it"
