"""What the neighbours' rewards add to S2R2L's reward, measured on trained S2R2L learners.

    python -m sb3_tsc.reproduce.neighbours <training folder> [...] --out DIR

S2R2L rewards agent i with ``(n r_i + sum_j r_j) / (n + |J(i)|)`` (:mod:`sb3_tsc.wrappers.s2r2l`).
For each training folder its latest checkpoint's learners play one greedy episode on the train
demand with the run's validation seed (as its validation episodes do), through the runner's
evaluation; a wrapper on top of the evaluation stack records, every control step, each agent's
own reward r_i (the env's, as the S2R2L wrapper receives it), the wrapper's reward, and whether
the agent's request decided the step (a decision point). At every decision point of agent i the
self part ``n r_i`` and the neighbours' part ``sum_j r_j`` are formed over the wrapper's
neighbour graph, on two bases: ``step`` (the decision's own control step) and ``transition``
(discounted from the decision to the next, as the learners' decision buffer stores it with the
default ``learner.decisions = "choice_points"``). The per-agent constant ``n + |J(i)|`` is left
out: it changes no per-agent ratio, share, correlation or sign (pooled numbers weigh agents with
more neighbours more). Written under ``--out``: ``neighbours.csv`` and ``neighbours.md`` (per training and
pooled); the per-step records are not kept (rerun the command to remake them).
"""

from __future__ import annotations

import csv
import io
import math
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pettingzoo.utils.wrappers import BaseParallelWrapper

from sb3_tsc.errors import ConfigError
from sb3_tsc.metrics import atomic_write_text, write_json
from sb3_tsc.reproduce.executor import code_version
from sb3_tsc.reproduce.oneline import OneLineParser, run_command
from sb3_tsc.runner import EnvFactory, TrainConfig, checkpoint_config, evaluate
from sb3_tsc.wrappers import SharedRewards, weighted_reward

BASES = ("step", "transition")
STATISTICS = ("std_ratio", "neighbour_variance_share", "correlation", "opposite_sign_share", "overlap_share", "neighbours_deciding_share")
COLUMNS = ("training", "basis", "decision_points", *STATISTICS, "self_weight", "seed", "validation_seed", "episode_s", "trained_episodes")
POOLED = "pooled"


@dataclass
class RewardLog:
    """Every control step of one episode: each agent's own reward, the S2R2L wrapper's reward and
    whether the agent's request decided the step.

    Parameters
    ----------
    neighbours:
        Agent -> its neighbours, in the wrapper's order.
    self_weight:
        The wrapper's weight n of an agent's own reward.
    gamma:
        Discount per control step within a transition (the learners').
    """

    neighbours: dict[str, list[str]]
    self_weight: float
    gamma: float = 0.99
    rewards: list[dict[str, float]] = field(default_factory=list)
    shared: list[dict[str, float]] = field(default_factory=list)
    deciding: list[dict[str, bool]] = field(default_factory=list)


@dataclass(frozen=True)
class DecisionPoint:
    """One decision of an agent: its self part ``n r_i``, its neighbours' part ``sum_j r_j`` and,
    per neighbour (the wrapper's order), whether it decided the same step too."""

    agent: str
    step: int
    own: float
    others: float
    deciding: tuple[bool, ...]


def shared_rewards_layer(env: Any) -> SharedRewards:
    """The S2R2L wrapper inside an env stack (padding wrappers may sit on top)."""
    layer = env
    while layer is not None:
        if isinstance(layer, SharedRewards):
            return layer
        layer = vars(layer).get("env")  # not getattr: wrappers forward unknown names downwards
    raise ConfigError("the evaluation env has no S2R2L reward wrapper; give an S2R2L training folder (scheme = 's2r2l')")


class RewardRecorder(BaseParallelWrapper):
    """Records a :class:`RewardLog` of every episode of the env stack below (unchanged otherwise)."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        wrapper = shared_rewards_layer(env)
        self.log = RewardLog({a: list(n) for a, n in wrapper.neighbours.items()}, wrapper.self_weight)

    def reset(self, seed=None, options=None):
        for records in (self.log.rewards, self.log.shared, self.log.deciding):
            records.clear()
        return self.env.reset(seed=seed, options=options)

    def step(self, actions):
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        own = {a: float(infos[a]["local_reward"]) for a in rewards}
        for a, reward in rewards.items():  # the parts must form what the wrapper gave
            expected = weighted_reward(own[a], [own[j] for j in self.log.neighbours[a] if j in own], self.log.self_weight)
            if not math.isclose(reward, expected, rel_tol=1e-9, abs_tol=1e-9):
                raise RuntimeError(f"agent {a}'s S2R2L reward {reward} is not its weighted local rewards {expected}: the wrapper changed")
        self.log.rewards.append(own)
        self.log.shared.append({a: float(r) for a, r in rewards.items()})
        self.log.deciding.append({a: bool(infos[a]["had_choice"]) for a in rewards})
        return obs, rewards, terms, truncs, infos


@dataclass(frozen=True)
class RecordingFactory(EnvFactory):
    """The runner's env factory, with a :class:`RewardRecorder` on every evaluation stack."""

    logs: list[RewardLog] = field(default_factory=list)

    def evaluation(self, train: TrainConfig, scenario: Any, config: Any, work_dir: str | Path) -> Any:
        env = RewardRecorder(super().evaluation(train, scenario, config, work_dir))
        self.logs.append(env.log)
        return env


def decision_points(log: RewardLog, basis: str = "step") -> list[DecisionPoint]:
    """Every agent's decision points with their two reward parts.

    Parameters
    ----------
    log:
        The episode's records.
    basis:
        ``step``: the rewards of the decision's own control step; ``transition``: discounted by
        ``log.gamma`` from the decision to the step before the agent's next one (or the end).
    """
    if basis not in BASES:
        raise ConfigError(f"unknown basis '{basis}'; choose one of {', '.join(BASES)}")
    n, steps = log.self_weight, len(log.rewards)
    points = []
    for agent, neighbours in log.neighbours.items():
        decided = [t for t in range(steps) if log.deciding[t].get(agent, False)]
        ends = [*decided[1:], steps] if basis == "transition" else [t + 1 for t in decided]
        for start, end in zip(decided, ends):
            discounts = log.gamma ** np.arange(end - start)
            own = sum(w * log.rewards[t][agent] for w, t in zip(discounts, range(start, end)))
            others = sum(w * sum(log.rewards[t][j] for j in neighbours) for w, t in zip(discounts, range(start, end)))
            deciding = tuple(log.deciding[start].get(j, False) for j in neighbours)
            points.append(DecisionPoint(agent, start, float(n * own), float(others), deciding))
    return points


def ratio(a: float, b: float) -> float:
    """``a / b``, NaN when ``b`` is zero or NaN (no spread to compare with)."""
    return float(a / b) if b and not math.isnan(b) else math.nan


def statistics(points: list[DecisionPoint]) -> dict[str, float]:
    """How the neighbours' part compares with the self part over ``points``.

    ``std_ratio``: std(neighbours) / std(self); ``neighbour_variance_share``:
    cov(neighbours, sum) / var(sum), the neighbours' share of the sum's variance (the self part's
    is one minus it); ``correlation``: Pearson's of the two parts; ``opposite_sign_share``: points
    where one part is positive and the other negative; ``overlap_share``: points at which at
    least one neighbour decides too; ``neighbours_deciding_share``: the mean share of the
    neighbours that do. Standard deviations and variances are population ones (ddof 0).
    """
    if not points:
        return {"decision_points": 0, **{name: math.nan for name in STATISTICS}}
    own = np.array([p.own for p in points])
    others = np.array([p.others for p in points])
    total = own + others
    covariance = float(np.mean((others - others.mean()) * (total - total.mean())))
    cross = float(np.mean((own - own.mean()) * (others - others.mean())))
    return {
        "decision_points": len(points),
        "std_ratio": ratio(others.std(), own.std()),
        "neighbour_variance_share": ratio(covariance, total.var()),
        "correlation": ratio(cross, own.std() * others.std()),
        "opposite_sign_share": float(np.mean(own * others < 0)),
        "overlap_share": float(np.mean([any(p.deciding) for p in points])),
        "neighbours_deciding_share": float(np.mean([np.mean(p.deciding) if p.deciding else 0.0 for p in points])),
    }


@dataclass
class TrainingRecord:
    """One training folder's greedy episode: its configuration, episodes trained, reward log and
    the episode's run folder."""

    folder: str
    train: TrainConfig
    trained_episodes: int
    log: RewardLog
    episode: Path


def training_config(folder: str | Path) -> tuple[TrainConfig, int]:
    """The configuration and trained episodes of an S2R2L training folder's latest checkpoint."""
    from sb3_tsc.runner.checkpoint import load_runner_state, resolve_checkpoint, saved_config

    checkpoint = resolve_checkpoint(folder)
    state = load_runner_state(checkpoint)
    train = saved_config(state, checkpoint)
    if train.scheme != "s2r2l":
        raise ConfigError(f"'{folder}' trained {train.scheme}, not S2R2L; give the folder of an S2R2L training")
    return train, int(state["episodes_done"])


def record_training(folder: str | Path, work_dir: str | Path, progress: bool = False) -> TrainingRecord:
    """One greedy episode of the folder's learners on the train demand at its validation seed.

    Parameters
    ----------
    folder:
        A training run folder (its latest checkpoint is used).
    work_dir:
        The episode's run folder (``metrics.csv``, ``summary.json``, ``sumo/``).
    progress:
        Show the episode's progress bar.
    """
    train, trained = training_config(folder)
    config = checkpoint_config(folder, scenario=train.training_scenario(), env={"seed": train.validation_seed}, label="s2r2l (train demand)")
    factory = RecordingFactory()
    evaluate(config, work_dir, progress=progress, factory=factory)
    log = factory.logs[-1]
    log.gamma = train.ppo.gamma if train.algorithm == "ppo" else train.learner.gamma
    return TrainingRecord(str(folder), train, trained, log, Path(work_dir))


def report_rows(records: list[TrainingRecord]) -> list[dict[str, Any]]:
    """One row per training and basis, then the pooled rows (every training's decision points)."""
    rows = []
    for basis in BASES:
        pooled: list[DecisionPoint] = []
        for record in records:
            points = decision_points(record.log, basis)
            pooled += points
            t = record.train
            rows.append({"training": record.folder, "basis": basis, **statistics(points), "self_weight": t.self_weight, "seed": t.seed,
                         "validation_seed": t.validation_seed, "episode_s": t.env.episode_s, "trained_episodes": record.trained_episodes})  # fmt: skip
        rows.append({"training": POOLED, "basis": basis, **statistics(pooled)})
    return rows


def csv_text(rows: list[dict[str, Any]]) -> str:
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return out.getvalue()


def markdown_text(rows: list[dict[str, Any]], command: str) -> str:
    """A short report: how the numbers were made, what they mean, and the table."""
    def fmt(value: Any) -> str:
        return "n/a" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.3f}"

    lines = [
        "# What the neighbours' rewards add to S2R2L",
        "",
        "One greedy episode per training (latest checkpoint) on the train demand at the run's validation seed. At each",
        "decision point of agent i: self part `n r_i`, neighbours' part `sum_j r_j` (r: the env's local rewards; the",
        "wrapper's division by `n + |J(i)|` is left out). Basis `step`: the decision's own control step; `transition`:",
        "discounted to the agent's next decision, as the learners store it. Pooled: every training's decision points.",
        "",
        "std ratio: std(neighbours) / std(self). Variance share: cov(neighbours, sum) / var(sum). Opposite: share of",
        "decision points where the parts have opposite signs. Overlap: share at which at least one neighbour decides too.",
        "",
        "| training | basis | decision points | std ratio | neighbours' variance share | correlation | opposite signs | overlap | neighbours deciding |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        stats = " | ".join(fmt(r[name]) for name in STATISTICS)
        lines.append(f"| {r['training']} | {r['basis']} | {r['decision_points']} | {stats} |")
    return "\n".join([*lines, "", f"Remake: `{command}`", ""])


def write_report(records: list[TrainingRecord], out: str | Path, command: str) -> list[dict[str, Any]]:
    """Write ``neighbours.csv`` and ``neighbours.md`` into ``out``; return the rows."""
    rows = report_rows(records)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "neighbours.csv", csv_text(rows))
    atomic_write_text(out / "neighbours.md", markdown_text(rows, command))
    return rows


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit code (0 written, 2 unusable input)."""
    parser = OneLineParser(prog="python -m sb3_tsc.reproduce.neighbours", description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="+", type=Path, metavar="FOLDER", help="S2R2L training run folders (their checkpoints/)")
    parser.add_argument("--out", type=Path, required=True, help="folder for neighbours.csv and neighbours.md")
    parser.add_argument("--progress", action="store_true", help="show each episode's progress bar")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    args = parser.parse_args(argv)
    command = " ".join(["python -m sb3_tsc.reproduce.neighbours", *map(str, args.folders), "--out", str(args.out)])

    def body() -> int:
        import torch

        code = code_version()  # as the study starts
        for folder in args.folders:
            training_config(folder)  # every folder checked before the first episode
        torch.set_num_threads(1)  # small networks: one thread is fastest, and the cores are shared
        records = []
        with tempfile.TemporaryDirectory(prefix="neighbours-") as tmp:
            for k, folder in enumerate(args.folders):
                print(f"{folder}: one greedy episode on the train demand", flush=True)
                records.append(record_training(folder, Path(tmp) / f"episode-{k}", args.progress))
        write_report(records, args.out, command)
        # which code made the report, as every reproduce run folder records it
        write_json(args.out / "run.json", {"kind": "neighbours", "folders": [str(f) for f in args.folders], "code": code})
        print(f"written: {args.out / 'neighbours.csv'}, {args.out / 'neighbours.md'}")
        return 0

    return run_command(parser.prog, body, args.debug)


if __name__ == "__main__":
    sys.exit(main())
