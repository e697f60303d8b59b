"""Command line of sb3-tsc.

    python experiments/run.py                      # the main job (see MAIN_JOB below)
    python experiments/run.py train --scheme s2r2l --episodes 50 --out runs/s2r2l
    python experiments/run.py train --resume runs/s2r2l
    python experiments/run.py evaluate --checkpoint runs/s2r2l --demand test
    python experiments/run.py evaluate --controller max-pressure --demand test --seconds 20000
    python experiments/run.py compare --controllers max-pressure fixed-time

The script parses arguments, builds one configuration and calls the runner; no algorithm lives
here. Bad input prints one line naming the problem and exits with code 2. (About 520 lines: the
whole command line, five commands and their options, reads best in one file.)
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.env import EnvConfig, SignalTiming
from sb3_tsc.env.actions import ACTIONS
from sb3_tsc.env.actions import SYNONYMS as ACTION_SYNONYMS
from sb3_tsc.env.observations import OBSERVATIONS
from sb3_tsc.env.rewards import REWARDS
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner.config import DEFAULT_COMPARE_SECONDS, EvalConfig, ScenarioConfig, TrainConfig, load_config

CONFIGS = Path(__file__).resolve().parent / "configs"
DEFAULT_CONFIG = CONFIGS / "thesis.toml"
# The main job: a short S2R2L training on the built-in grid, then greedy S2R2L and Max Pressure
# on the test demand. Small on purpose (a few minutes on 2 cores); it shows the pipeline, it is
# far too short to learn a good policy.
MAIN_JOB = {"episodes": 3, "train_seconds": 2000.0, "eval_seconds": 4000.0}
# Defaults shown in --help come from the run configurations themselves (argparse defaults are
# None, so an option not given leaves the configuration's value).
ENV, TIMING, SCENARIO, EVAL = EnvConfig(), SignalTiming(), ScenarioConfig(), EvalConfig()
TRAIN = load_config(DEFAULT_CONFIG)  # train's defaults are the default configuration file's


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit code 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def _cycle(text: str) -> float | str:
    """A fixed-time cycle: seconds, or ``program`` for each light's own."""
    return "program" if text == "program" else _positive(float)(text)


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


def _add_episode_args(p: argparse.ArgumentParser, default_seconds: str, default_demand: str = SCENARIO.demand, overwrite: bool = True) -> None:
    e = p.add_argument_group("episode")
    e.add_argument("--seconds", type=_positive(float), help=f"episode length in simulated s (default {default_seconds})")
    e.add_argument("--seed", type=int, help=f"seed (default {ENV.seed})")
    e.add_argument("--demand", help=f"built-in grid demand schedule: train or test (default {default_demand})")
    e.add_argument("--max-green-s", type=float, help=f"maximum green (default {TIMING.max_green_s:g})")
    e.add_argument("--no-progress", action="store_true", help="no progress bar")
    e.add_argument("--out", help="run folder (default runs/<command>-<time>)")
    if overwrite:  # trainings are continued (--resume), never replaced
        e.add_argument("--overwrite", action="store_true", help="replace a finished run (or one of another kind) in --out; the old one comes back if the new run fails")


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
    g.add_argument("--reading", help="read the grid's schedule per_pair (each OD pair p/s) or per_origin (each origin p/s) (default: the schedule's)")
    g.add_argument("--demand-scale", type=_positive(float), help="multiply the grid's schedule by this factor (default 1)")
    g.add_argument("--rows", type=_positive(int), help=f"built-in grid rows (default {SCENARIO.rows})")
    g.add_argument("--cols", type=_positive(int), help=f"built-in grid columns (default {SCENARIO.cols})")
    g.add_argument("--net", help="your own SUMO network (.net.xml) instead of the built-in grid")
    g.add_argument("--routes", nargs="+", help="route/trip files for --net")
    g.add_argument("--sumocfg", help="a SUMO configuration instead of --net/--routes")
    g.add_argument("--reality", metavar="TOML", help="a stand-in for the real network: a TOML file of reality settings (drivers, demand, detectors; see docs/your-own-network.md)")
    t = p.add_argument_group("signals and SUMO")
    t.add_argument("--warmup-s", type=float, help=f"Max Pressure warm-up before control and metrics (default {ENV.warmup_s:g})")
    t.add_argument("--min-green-s", type=float, help=f"(default {TIMING.min_green_s:g})")
    t.add_argument("--yellow-s", type=float, help=f"yellow of every light (default: each light's program's, else {TIMING.yellow_s:g})")
    t.add_argument("--all-red-s", type=float, help=f"all-red of every light (default: each light's program's, else {TIMING.all_red_s:g})")
    t.add_argument("--control-step-s", type=float, help=f"(default {TIMING.control_step_s:g})")
    t.add_argument(
        "--max-depart-delay-s",
        help=f"drop (and count) vehicles that cannot enter within this many s; 'none' keeps them all (default {ENV.max_depart_delay_s:g})",
    )
    t.add_argument("--backend", help=f"libsumo or traci (default {ENV.backend})")
    t.add_argument("--gui", action="store_true", help="watch in sumo-gui (uses traci)")


def _max_depart_delay(text: str) -> float | None:
    if str(text).lower() == "none":
        return None
    try:
        return float(text)
    except ValueError:
        raise ConfigError(f"--max-depart-delay-s '{text}' is not a number; give seconds or 'none'") from None


def _given(**values: Any) -> dict[str, Any]:
    return {k: v for k, v in values.items() if v is not None}


def _env_changes(args: argparse.Namespace) -> dict[str, Any]:
    """The environment settings given on the command line (the seed aside), as changes to a configuration."""
    changes = _given(episode_s=args.seconds)
    timing = _given(max_green_s=args.max_green_s)
    if hasattr(args, "warmup_s"):  # commands with the signal options
        changes.update(_given(warmup_s=args.warmup_s, backend=args.backend, gui=args.gui or None))
        if args.max_depart_delay_s is not None:
            changes["max_depart_delay_s"] = _max_depart_delay(args.max_depart_delay_s)
        timing.update(
            _given(control_step_s=args.control_step_s, yellow_s=args.yellow_s, all_red_s=args.all_red_s, min_green_s=args.min_green_s)
        )
        if args.yellow_s is not None or args.all_red_s is not None:  # given: instead of the programs' own
            changes["clearance_from_program"] = False
    if timing:
        changes["timing"] = timing
    return changes


def _scenario_options(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario options given on the command line (grid options with your own files are refused)."""
    if args.net or args.sumocfg:
        grid = [f"--{k}" for k in ("rows", "cols", "demand") if getattr(args, k) is not None]
        if grid:
            raise ConfigError(f"{', '.join(grid)} apply to the built-in grid, not to --net/--sumocfg; drop them")
    return _given(
        rows=args.rows,
        cols=args.cols,
        demand=args.demand,
        probabilities=args.probabilities,
        reading=args.reading,
        demand_scale=args.demand_scale,
        net=args.net,
        routes=args.routes,
        sumocfg=args.sumocfg,
        reality=_settings_file(args.reality, "reality"),
        randomise=_settings_file(getattr(args, "randomise", None), "randomise"),
    )


def _settings_file(path: str | None, table: str) -> dict[str, Any] | None:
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


def _scenario_horizon(scenario: ScenarioConfig, args: argparse.Namespace) -> float | None:
    """The episode length your own files give (their .sumocfg's end, else their last departure),
    said in one line; None when --seconds is given or the files give none."""
    found = scenario.horizon() if args.seconds is None else None
    if found is None:
        return None
    seconds, source = found
    print(f"episode: {seconds:g} s, {source} (give --seconds for another length)", flush=True)
    return seconds


def _eval_config(args: argparse.Namespace, **defaults: Any) -> EvalConfig:
    """The evaluation the options describe (a rule-based controller on a scenario)."""
    scenario = ScenarioConfig(**_scenario_options(args))
    horizon = _scenario_horizon(scenario, args)
    if horizon is not None:
        defaults = {**defaults, "episode_s": horizon}
    env = EnvConfig.from_dict({**defaults, **_env_changes(args), **_given(seed=args.seed)})
    cycle = {} if args.cycle_s is None else {"cycle_s": None if args.cycle_s == "program" else args.cycle_s}
    return EvalConfig(env=env, scenario=scenario, **_given(controller=getattr(args, "controller", None)), **cycle)


def _default_out(command: str) -> Path:
    return Path("runs") / f"{command}-{time.strftime('%Y%m%d-%H%M%S')}"


# -- commands ---------------------------------------------------------------------------------------


def cmd_evaluate(args: argparse.Namespace) -> int:
    from sb3_tsc.report import comparison_text
    from sb3_tsc.runner import checkpoint_config, evaluate

    if args.checkpoint:
        stray = [f"--{k.replace('_', '-')}" for k, v in vars(args).items() if k in ("controller", "cycle_s", "rows", "cols", "probabilities") and v is not None]
        if stray:
            raise ConfigError(f"{', '.join(stray)} do not apply to --checkpoint (the learners fix the grid and act themselves); drop them")
        env = {**_env_changes(args), **_given(seed=args.seed)}
        options = _scenario_options(args)
        scenario = ScenarioConfig(**options) if options.keys() & {"net", "sumocfg"} else None
        config = checkpoint_config(args.checkpoint, demand=args.demand, scenario=scenario, env=env)
        if scenario is None and options.keys() & {"reading", "demand_scale", "reality"}:
            changes = _given(reading=args.reading, demand_scale=args.demand_scale, reality=options.get("reality"))
            config = replace(config, scenario=ScenarioConfig.from_dict({**config.scenario.to_dict(), **changes}))
        out = Path(args.out) if args.out else _default_out("evaluate-checkpoint")
    else:
        config = _eval_config(args)
        out = Path(args.out) if args.out else _default_out(f"evaluate-{config.controller}")
    summary = evaluate(config, out, progress=not args.no_progress, overwrite=args.overwrite)
    print(comparison_text([summary]))
    print(f"run folder: {out}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from sb3_tsc.runner.compare import compare_controllers

    config = _eval_config(args, episode_s=DEFAULT_COMPARE_SECONDS)
    out = Path(args.out) if args.out else _default_out("compare")
    compare_controllers(config, args.controllers, out, progress=not args.no_progress, overwrite=args.overwrite)
    return 0


def _train_config(args: argparse.Namespace) -> TrainConfig:
    from sb3_tsc.runner.config import load_config

    options = {k: v for k, v in _scenario_options(args).items() if k not in ("rows", "cols", "demand")}
    scenario = ScenarioConfig(**options) if options else None
    env = {**_env_changes(args), **_given(observation=args.observation, reward=args.reward, actions=args.actions)}
    horizon = _scenario_horizon(scenario, args) if scenario is not None else None
    if horizon is not None:
        env["episode_s"] = horizon
    return load_config(args.config).with_overrides(
        scenario=scenario,
        rows=args.rows,
        cols=args.cols,
        scheme=args.scheme,
        self_weight=args.self_weight,
        learners=args.learners,
        agent_id_feature=True if args.agent_id else None,
        episodes=args.episodes,
        seed=args.seed,
        train_demand=args.demand,
        save_replay_buffers=True if args.save_replay_buffers else None,
        sim_workers=args.sim_workers,
        validation_every=args.validation_every,
        env=env or None,
    )


# what --resume may be given beside it (the rest is the run's own)
_RESUME_OPTIONS = {"resume", "episodes", "no_progress", "out", "func", "command"}


def cmd_train(args: argparse.Namespace) -> int:
    from sb3_tsc.runner import train

    if args.resume:
        out = Path(args.resume)
        if args.out and Path(args.out) != out:
            raise ConfigError("--resume continues the run in its own folder; drop --out")
        # every option's dest is its name: name the ones given, as the user typed them
        given = sorted(k for k, v in vars(args).items() if k not in _RESUME_OPTIONS and v not in (None, False) and not (k == "config" and Path(v).resolve() == DEFAULT_CONFIG.resolve()))
        if given:
            raise ConfigError(f"--resume continues the run with its own settings; drop {', '.join('--' + k.replace('_', '-') for k in given)}")
        summaries = train(None, out, resume=True, progress=not args.no_progress, episodes=args.episodes)
    else:
        config = _train_config(args)
        out = Path(args.out) if args.out else _default_out(f"train-{config.scheme}")
        summaries = train(config, out, progress=not args.no_progress)
    print(f"trained {len(summaries)} episode(s); run folder: {out}")
    if args.resume and not summaries:
        print("the run had trained all its episodes already; give --episodes N (more than it has) to extend it")
    print(f"evaluate it:  python experiments/run.py evaluate --checkpoint {out}")
    print(f"watch it:     tensorboard --logdir {out}")
    return 0


def cmd_main(args: argparse.Namespace) -> int:
    """Short S2R2L training, then S2R2L (greedy) and Max Pressure on the test demand."""
    from sb3_tsc.metrics import atomic_write_text
    from sb3_tsc.report import comparison_csv, comparison_markdown, comparison_text
    from sb3_tsc.runner import checkpoint_config, evaluate, load_config
    from sb3_tsc.runner.training import train_or_continue

    out = Path(args.out) if args.out else _default_out("main")
    if (out / "comparison.md").exists():
        raise ConfigError(f"'{out}' already holds a finished main job; choose another --out")
    config = load_config(DEFAULT_CONFIG).with_overrides(
        scheme="s2r2l", episodes=MAIN_JOB["episodes"], seed=args.seed or 0, env={"episode_s": MAIN_JOB["train_seconds"]}
    )
    progress = not args.no_progress
    print(f"training S2R2L: {config.episodes} episodes of {config.env.episode_s:g} simulated s on the train demand", flush=True)
    train_or_continue(config, out / "train", progress=progress)  # a rerun after a kill continues the training
    test_episode = {"episode_s": MAIN_JOB["eval_seconds"]}
    print(f"evaluating S2R2L (greedy) on one {MAIN_JOB['eval_seconds']:g} s test-demand episode", flush=True)
    learned = evaluate(checkpoint_config(out / "train", env=test_episode), out / "s2r2l", progress, overwrite=True)  # the job's own folder: a rerun redoes it
    print(f"  {_summary_line(learned)}", flush=True)
    print("evaluating Max Pressure on the same episode", flush=True)
    mp_env = EnvConfig.from_dict({**config.env.to_dict(), **test_episode, "seed": config.seed})
    mp = evaluate(EvalConfig(env=mp_env, scenario=ScenarioConfig(demand="test"), controller="max-pressure"), out / "max-pressure", progress, overwrite=True)
    print(f"  {_summary_line(mp)}", flush=True)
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


def _summary_line(summary: dict[str, Any]) -> str:
    """One line of an evaluation's headline figures (a figure no trip gave shows as n/a)."""

    def figure(key: str, digits: int) -> str:
        value = summary.get(key)
        return "n/a" if value is None or value != value else f"{value:.{digits}f}"

    return f"delay {figure('mean_avg_delay_s', 1)} s, trip delay {figure('trip_delay_s', 1)} s, throughput {figure('throughput_veh_h', 0)} veh/h"


def cmd_reproduce(args: argparse.Namespace) -> int:
    from sb3_tsc.reproduce import execute, load_plan, plan_runs, scale_from_plan
    from sb3_tsc.reproduce.backends import check_executor
    from sb3_tsc.reproduce.executor import check_folders
    from sb3_tsc.reproduce.report import write_reports

    plan = load_plan(args.plan)  # checked whole: a bad plan stops here, before any run
    if args.net or args.sumocfg:  # every run of the plan on your own files instead of the grid
        ScenarioConfig(**_given(net=args.net, routes=args.routes, sumocfg=args.sumocfg)).build()  # checked before anything runs
        plan = plan.on_files(
            net=args.net and str(Path(args.net).resolve()),
            routes=tuple(str(Path(r).resolve()) for r in args.routes or ()),
            sumocfg=args.sumocfg and str(Path(args.sumocfg).resolve()),
        )
    elif args.routes:
        raise ConfigError("--routes needs --net; give the network the routes belong to")
    scale = scale_from_plan(plan, args.scale)
    out = Path(args.out)
    check_executor(args.executor, args.address)
    if "search" in args.experiments:  # its own protocol: it proposes runs as the trials finish
        from sb3_tsc.reproduce.search import Search

        if args.executor != "local":
            raise ConfigError("reproduce search runs on local processes; drop --executor ray")
        print(f"written: {Search(plan, scale, out, CONFIGS, workers=args.workers).run()}")
        args.experiments = [e for e in args.experiments if e != "search"]
        if not args.experiments:
            return 0
    runs = plan_runs(args.experiments, scale, plan)
    check_folders(runs, out, CONFIGS)  # runs made with other settings are refused before anything is printed or run
    where = "Ray" if args.executor == "ray" else "local"
    if args.workers:
        workers = f"{args.workers} {where} worker{'s' if args.workers != 1 else ''}"
    else:
        workers = "one local worker per core" if args.executor == "local" else "a Ray worker per cluster CPU"
    trains = any(run.kind == "train" for run in runs)
    print(f"{len(runs)} runs, {scale.describe(training=trains)}, {workers}, into {out}", flush=True)
    idle = _never_learning(runs, out)
    if idle:
        print(f"note: at this scale {idle} of the trainings never start learning (learning_starts not reached): their learners keep "
              "their initial weights, so the schemes give the same numbers; this scale checks the pipeline", flush=True)  # fmt: skip
    status = execute(runs, out, CONFIGS, workers=args.workers, executor=args.executor, address=args.address)
    failed = [k for k, v in status.items() if not v.startswith(("finished", "skipped (finished)"))]
    written = write_reports(args.experiments, out, scale, plan)
    for path in written:
        print(f"written: {path}")
    if failed:
        print(f"{len(failed)} run(s) did not finish: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _never_learning(runs: list, out: Path) -> int:
    """How many training runs of a run set end before their learners' ``learning_starts``."""
    from sb3_tsc.reproduce.executor import run_config

    idle = 0
    for run in runs:
        if run.kind == "train":
            try:
                config = run_config(run, out, CONFIGS)
            except ConfigError:
                continue  # the run itself fails and is reported with the others
            idle += config.never_learns
    return idle


def _add_mdp_args(p: argparse.ArgumentParser) -> None:
    m = p.add_argument_group("MDP (saved with the run; evaluate --checkpoint and --resume use the run's)")
    m.add_argument("--observation", help=f"what agents observe: {', '.join(OBSERVATIONS)} (default from --config; thesis.toml: {TRAIN.env.observation})")
    m.add_argument("--reward", help=f"what agents are rewarded for: {', '.join(REWARDS)} (default from --config; thesis.toml: {TRAIN.env.reward})")
    m.add_argument("--actions", help=f"what agents choose: {', '.join([*ACTIONS, *ACTION_SYNONYMS])} (one per green phase of the light's program; default {TRAIN.env.actions})")


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="run.py", description="sb3-tsc: traffic-signal control on SUMO", epilog="Errors are one line (exit code 2); add --debug anywhere for the full traceback.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    mj = sub.add_parser("main", help="the main job: short S2R2L training, then S2R2L vs Max Pressure on the test demand")
    mj.add_argument("--seed", type=int, default=0, help="seed of the training and of the test episode (default 0)")
    mj.add_argument("--out", help="folder (default runs/main-<time>)")
    mj.add_argument("--no-progress", action="store_true", help="no progress bars (one line per episode still)")
    mj.set_defaults(func=cmd_main)

    tr = sub.add_parser("train", help="train learners (one per agent, or shared) on the built-in grid or your own network (--net/--sumocfg)")
    tr.add_argument("--config", default=str(DEFAULT_CONFIG), help="TOML configuration (default experiments/configs/thesis.toml)")
    tr.add_argument("--scheme", help=f"idql, s2rl or s2r2l (default from --config; thesis.toml: {TRAIN.scheme})")
    tr.add_argument("--self-weight", type=float, help=f"S2R2L weight n of the agent's own reward (default from --config; thesis.toml: {TRAIN.self_weight:g})")
    tr.add_argument("--learners", help=f"independent or shared (default from --config; thesis.toml: {TRAIN.learners})")
    tr.add_argument("--agent-id", action="store_true", help="shared learners: append a one-hot agent id")
    tr.add_argument("--episodes", type=_positive(int), help=f"training episodes (default from --config; thesis.toml: {TRAIN.episodes})")
    tr.add_argument("--save-replay-buffers", action="store_true", help="checkpoint the replay buffers too (large)")
    tr.add_argument("--sim-workers", type=_positive(int), help=f"simulation processes feeding the learners, K episodes at a time (default from --config; thesis.toml: {TRAIN.sim_workers})")
    tr.add_argument(
        "--validation-every",
        type=int,
        metavar="K",
        help=f"a greedy validation episode on the train demand every K episodes, the best learners kept in best/ (default from --config; thesis.toml: {TRAIN.validation_every}; 0 never)",
    )
    _add_mdp_args(tr)
    tr.add_argument("--randomise", metavar="TOML", help="domain randomisation: a TOML file of reality ranges, e.g. tau_s = [0.8, 1.6]; each training episode draws its own")
    tr.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its last complete episode")
    _add_episode_args(tr, default_seconds=f"from --config; thesis.toml: {TRAIN.env.episode_s:g}", default_demand=f"from --config; thesis.toml: {TRAIN.train_demand}", overwrite=False)
    _add_scenario_args(tr)
    tr.set_defaults(func=cmd_train)

    ev = sub.add_parser("evaluate", help="one recorded episode of a controller or of trained learners")
    ev.add_argument(
        "--controller",
        help=f"max-pressure (thesis equations 5.1-5.3, on edges), max-pressure-lane (on lanes; the stronger benchmark with turn lanes), "
        "fixed-time, random, or the network's own programs run by SUMO: sumo-static, sumo-actuated, sumo-delay "
        f"(default {EVAL.controller})",
    )
    ev.add_argument("--checkpoint", metavar="DIR", help="evaluate the trained learners of a training run (greedy)")
    ev.add_argument("--cycle-s", type=_cycle, help=f"fixed-time cycle length in s, or 'program' for each light's own (default {EVAL.cycle_s:g}; the splits are the program's)")
    _add_episode_args(ev, default_seconds=f"{ENV.episode_s:g}; with --checkpoint the run's")
    _add_scenario_args(ev)
    ev.set_defaults(func=cmd_evaluate)

    rp = sub.add_parser("reproduce", help="the experiments of thesis section 5.6, and sim2real (chapter 6); skips runs already finished")
    rp.add_argument("experiments", nargs="+", choices=["calibration", "weights", "training", "testing", "sensitivity", "tsne", "networks", "all", "search", "fullscale", "sim2real"])
    rp.add_argument("--scale", default="reduced", help="quick, reduced (default) or paper")
    rp.add_argument("--out", default="results", help="results root (default results/)")
    rp.add_argument("--workers", type=_positive(int), help="parallel runs (default: one per core, or the Ray cluster's CPUs)")
    rp.add_argument("--executor", choices=["local", "ray"], default="local", help="local processes (default) or a Ray cluster")
    rp.add_argument("--address", help="Ray cluster address for --executor ray (default: start a local Ray instance)")
    rp.add_argument("--plan", default=str(CONFIGS / "reproduce.toml"), help="experiment plan (default experiments/configs/reproduce.toml)")
    rp.add_argument("--net", help="run every experiment on your own network (.net.xml) instead of the built-in grid; choose another --out")
    rp.add_argument("--routes", nargs="+", help="route/trip files for --net")
    rp.add_argument("--sumocfg", help="run every experiment on your own .sumocfg instead of the built-in grid; choose another --out")
    rp.set_defaults(func=cmd_reproduce)

    cp = sub.add_parser("compare", help="several controllers on the same scenario, tabulated")
    cp.add_argument("--controllers", nargs="+", default=["max-pressure", "fixed-time"], help="controllers to compare")
    cp.add_argument("--cycle-s", type=_cycle, help=f"fixed-time cycle length in s, or 'program' for each light's own (default {EVAL.cycle_s:g}; the splits are the program's)")
    _add_episode_args(cp, default_seconds=f"{DEFAULT_COMPARE_SECONDS:g}")
    _add_scenario_args(cp)
    cp.set_defaults(func=cmd_compare)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = make_parser()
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


if __name__ == "__main__":
    sys.exit(main())
