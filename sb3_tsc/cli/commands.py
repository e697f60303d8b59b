"""The commands: the main job, ``train``, ``evaluate``, ``compare`` and ``reproduce``.

Each takes the parsed arguments (``args.configs`` is the folder of the run configurations and
plans) and returns the exit code.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from sb3_tsc.cli.options import default_out, env_changes, eval_config, given, map_protocol, scenario_horizon, scenario_options
from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError
from sb3_tsc.runner.config import ScenarioConfig, TrainConfig, merged
from sb3_tsc.runner.eval_config import DEFAULT_COMPARE_SECONDS, EvalConfig

DEFAULT_CONFIG_NAME = "thesis.toml"
# The main job: a short S2R2L training on the built-in grid, then greedy S2R2L and Max Pressure
# on the test demand. Small on purpose (a few minutes on 2 cores); it shows the pipeline, it is
# far too short to learn a good policy.
MAIN_JOB = {"episodes": 3, "train_seconds": 2000.0, "eval_seconds": 4000.0}


def cmd_evaluate(args: argparse.Namespace) -> int:
    from sb3_tsc.report import comparison_text
    from sb3_tsc.runner import checkpoint_config, evaluate

    if args.checkpoint:
        stray = [f"--{k.replace('_', '-')}" for k, v in vars(args).items() if k in ("controller", "cycle_s", "rows", "cols", "probabilities") and v is not None]
        if stray:
            raise ConfigError(f"{', '.join(stray)} do not apply to --checkpoint (the learners fix the grid and act themselves); drop them")
        env = merged(map_protocol(args), {**env_changes(args), **given(seed=args.seed)})
        options = scenario_options(args)
        scenario = ScenarioConfig(**options) if options.keys() & {"net", "sumocfg", "benchmark_map"} else None
        config = checkpoint_config(args.checkpoint, demand=args.demand, scenario=scenario, env=env)
        if scenario is None and options.keys() & {"reading", "demand_scale", "reality"}:
            changes = given(reading=args.reading, demand_scale=args.demand_scale, reality=options.get("reality"))
            config = replace(config, scenario=ScenarioConfig.from_dict({**config.scenario.to_dict(), **changes}))
        out = Path(args.out) if args.out else default_out("evaluate-checkpoint")
    else:
        config = eval_config(args)
        out = Path(args.out) if args.out else default_out(f"evaluate-{config.controller}")
    summary = evaluate(config, out, progress=not args.no_progress, overwrite=args.overwrite)
    print(comparison_text([summary]))
    print(f"run folder: {out}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from sb3_tsc.runner.compare import compare_controllers

    config = eval_config(args, episode_s=DEFAULT_COMPARE_SECONDS)
    out = Path(args.out) if args.out else default_out("compare")
    compare_controllers(config, args.controllers, out, progress=not args.no_progress, overwrite=args.overwrite)
    return 0


def train_config(args: argparse.Namespace) -> TrainConfig:
    from sb3_tsc.runner.config import load_config

    options = {k: v for k, v in scenario_options(args).items() if k not in ("rows", "cols", "demand")}
    scenario = ScenarioConfig(**options) if options else None
    env = merged(map_protocol(args), {**env_changes(args), **given(observation=args.observation, reward=args.reward, actions=args.actions)})
    horizon = scenario_horizon(scenario, args) if scenario is not None else None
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
RESUME_OPTIONS = {"resume", "episodes", "no_progress", "out", "func", "command", "configs"}


def cmd_train(args: argparse.Namespace) -> int:
    from sb3_tsc.runner import train

    if args.resume:
        out = Path(args.resume)
        if args.out and Path(args.out) != out:
            raise ConfigError("--resume continues the run in its own folder; drop --out")
        # every option's dest is its name: name the ones given, as the user typed them
        stray = sorted(k for k, v in vars(args).items() if k not in RESUME_OPTIONS and v not in (None, False) and not (k == "config" and Path(v).resolve() == (args.configs / DEFAULT_CONFIG_NAME).resolve()))
        if stray:
            raise ConfigError(f"--resume continues the run with its own settings; drop {', '.join('--' + k.replace('_', '-') for k in stray)}")
        summaries = train(None, out, resume=True, progress=not args.no_progress, episodes=args.episodes)
    else:
        config = train_config(args)
        out = Path(args.out) if args.out else default_out(f"train-{config.scheme}")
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

    out = Path(args.out) if args.out else default_out("main")
    if (out / "comparison.md").exists():
        raise ConfigError(f"'{out}' already holds a finished main job; choose another --out")
    config = load_config(args.configs / DEFAULT_CONFIG_NAME).with_overrides(
        scheme="s2r2l", episodes=MAIN_JOB["episodes"], seed=args.seed or 0, env={"episode_s": MAIN_JOB["train_seconds"]}
    )
    progress = not args.no_progress
    print(f"training S2R2L: {config.episodes} episodes of {config.env.episode_s:g} simulated s on the train demand", flush=True)
    train_or_continue(config, out / "train", progress=progress)  # a rerun after a kill continues the training
    test_episode = {"episode_s": MAIN_JOB["eval_seconds"]}
    print(f"evaluating S2R2L (greedy) on one {MAIN_JOB['eval_seconds']:g} s test-demand episode", flush=True)
    learned = evaluate(checkpoint_config(out / "train", env=test_episode), out / "s2r2l", progress, overwrite=True)  # the job's own folder: a rerun redoes it
    print(f"  {summary_line(learned)}", flush=True)
    print("evaluating Max Pressure on the same episode", flush=True)
    mp_env = EnvConfig.from_dict({**config.env.to_dict(), **test_episode, "seed": config.seed})
    mp = evaluate(EvalConfig(env=mp_env, scenario=ScenarioConfig(demand="test"), controller="max-pressure"), out / "max-pressure", progress, overwrite=True)
    print(f"  {summary_line(mp)}", flush=True)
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


def summary_line(summary: dict[str, Any]) -> str:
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
    on_maps = [e for e in args.experiments if e in ("resco", "resco-search")]
    if on_maps and (args.net or args.sumocfg or args.routes):
        raise ConfigError(f"reproduce {on_maps[0]} runs RESCO's own maps; drop --net/--routes/--sumocfg, or run the other experiments without {on_maps[0]}")
    if args.net or args.sumocfg:  # every run of the plan on your own files instead of the grid
        ScenarioConfig(**given(net=args.net, routes=args.routes, sumocfg=args.sumocfg)).build()  # checked before anything runs
        plan = plan.on_files(
            net=args.net and str(Path(args.net).resolve()),
            routes=tuple(str(Path(r).resolve()) for r in args.routes or ()),
            sumocfg=args.sumocfg and str(Path(args.sumocfg).resolve()),
        )
    elif args.routes:
        raise ConfigError("--routes needs --net; give the network the routes belong to")
    if args.reading or args.demand_scale:  # the grid's demand at another level than the plan's
        plan = plan.at_demand(reading=args.reading, demand_scale=args.demand_scale)
    scale = scale_from_plan(plan, args.scale)
    out = Path(args.out)
    check_executor(args.executor, args.address)
    if "search" in args.experiments:  # its own protocol: it proposes runs as the trials finish
        from sb3_tsc.reproduce.search import Search

        if args.executor != "local":
            raise ConfigError("reproduce search runs on local processes; drop --executor ray")
        print(f"written: {Search(plan, scale, out, args.configs, workers=args.workers).run()}")
        args.experiments = [e for e in args.experiments if e != "search"]
        if not args.experiments:
            return 0
    runs = plan_runs(args.experiments, scale, plan)
    check_folders(runs, out, args.configs)  # runs made with other settings are refused before anything is printed or run
    where = "Ray" if args.executor == "ray" else "local"
    if args.workers:
        workers = f"{args.workers} {where} worker{'s' if args.workers != 1 else ''}"
    else:
        workers = "one local worker per core" if args.executor == "local" else "a Ray worker per cluster CPU"
    trains = any(run.kind == "train" for run in runs)
    if args.experiments == on_maps[:1]:
        described = plan.section(on_maps[0]).describe(scale)
    elif args.experiments == ["calibration"] and plan.calibration is not None:
        described = plan.calibration.describe(scale)
    else:
        described = scale.describe(training=trains)
    print(f"{len(runs)} runs, {described}, {workers}, into {out}", flush=True)
    idle = never_learning(runs, out, args.configs)
    if idle:
        print(f"note: at this scale {idle} of the trainings never start learning (learning_starts not reached): their learners keep "
              "their initial weights, so the schemes give the same numbers; this scale checks the pipeline", flush=True)  # fmt: skip
    status = execute(runs, out, args.configs, workers=args.workers, executor=args.executor, address=args.address)
    failed = [k for k, v in status.items() if not v.startswith(("finished", "skipped (finished)"))]
    written = write_reports(args.experiments, out, scale, plan)
    for path in written:
        print(f"written: {path}")
    if failed:
        print(f"{len(failed)} run(s) did not finish: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def never_learning(runs: list, out: Path, configs: Path) -> int:
    """How many training runs of a run set end before their learners' ``learning_starts``."""
    from sb3_tsc.reproduce.executor import run_config

    idle = 0
    for run in runs:
        if run.kind == "train":
            try:
                config = run_config(run, out, configs)
            except ConfigError:
                continue  # the run itself fails and is reported with the others
            idle += config.never_learns
    return idle
