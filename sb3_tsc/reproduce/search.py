"""How the tuned configuration is chosen: an Optuna search scored on validation only.

The protocol (``[search]`` of ``experiments/configs/reproduce.toml``):

1. Max Pressure runs one episode of the train demand for every validation seed: the reference.
2. Each trial trains the searched scheme from the base configuration with the trial's settings
   (``[search.space]``: dotted configuration paths, a list of choices or ``{low, high, log}``)
   for the scale's training episodes, with a training seed of its own, then its final learners
   act greedily on one train-demand episode per validation seed.
3. Its score is the mean over validation seeds of ``(delay / MP delay + trip delay / MP trip
   delay) / 2 + penalty * max(0, 0.99 - throughput / MP throughput)``: lower is better, 1.0 is
   Max Pressure's, and passing fewer vehicles than 99 % of MP's is charged.
4. Optuna's TPE sampler proposes trials in batches of ``workers`` (seeded by the batch's first
   trial number, from the finished trials only, so an interrupted search proposes the same
   trials again when rerun and its unfinished trainings resume).
5. The best ``recheck_top`` trials are trained again with ``recheck_seeds``; the one of the
   lowest mean score over all its trainings is chosen.

The test demand is never run. Everything lands under ``search/``: one folder per trial
(``trial.json`` with settings and scores), ``trials.csv``, ``chosen.json`` and ``summary.md``.
Its plan, the ``[search]`` table, is :class:`~sb3_tsc.reproduce.search_plan.SearchPlan`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError
from sb3_tsc.metrics import atomic_write_text, read_summary, write_json
from sb3_tsc.reproduce.executor import execute
from sb3_tsc.reproduce.plan import Plan
from sb3_tsc.reproduce.search_plan import SearchPlan, space_entry
from sb3_tsc.reproduce.specs import RunSpec, Scale
from sb3_tsc.reproduce.tables import markdown_table, write_csv

__all__ = ["ROOT", "Search", "SearchPlan", "distribution", "overrides", "trial_score"]

ROOT = "search"
THROUGHPUT_FLOOR = 0.99  # the target: at least 99 % of Max Pressure's throughput


def distribution(path: str, spec: Any):
    """The Optuna distribution of one ``[search.space]`` entry (checked by :func:`space_entry`)."""
    from optuna.distributions import CategoricalDistribution, FloatDistribution

    entry = space_entry(path, spec)
    if isinstance(entry, tuple):
        return CategoricalDistribution(entry)
    return FloatDistribution(entry["low"], entry["high"], log=entry["log"])


def overrides(params: dict[str, Any]) -> dict[str, Any]:
    """Dotted paths -> nested overrides, e.g. ``{"learner.exploration.decay": 0.99}`` ->
    ``{"learner": {"exploration": {"decay": 0.99}}}``."""
    nested: dict[str, Any] = {}
    for path, value in params.items():
        node = nested
        *parents, leaf = path.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return nested


def trial_score(trial: list[dict[str, Any]], reference: list[dict[str, Any]], penalty: float) -> float:
    """Mean over validation seeds of the delay and trip delay relative to Max Pressure's, with
    ``penalty`` per unit of throughput share below 0.99 (both lists in the same seed order)."""
    scores = []
    for s, mp in zip(trial, reference, strict=True):
        relative = 0.5 * (s["mean_avg_delay_s"] / mp["mean_avg_delay_s"] + s["trip_delay_s"] / mp["trip_delay_s"])
        shortfall = max(0.0, THROUGHPUT_FLOOR - s["throughput_veh_h"] / mp["throughput_veh_h"])
        scores.append(relative + penalty * shortfall)
    return float(sum(scores) / len(scores))


class Search:
    """Runs the protocol of this module over the executor.

    Parameters
    ----------
    plan:
        The experiment plan (its ``[search]`` and ``[scenario]``).
    scale:
        Training episodes and their length for every trial.
    root:
        Results root; everything goes to ``root/search/``.
    configs_dir:
        Folder of the base configuration.
    workers:
        Runs at a time (also the trials proposed per batch).
    echo:
        Print progress lines.
    """

    def __init__(self, plan: Plan, scale: Scale, root: Path, configs_dir: Path, workers: int | None = None, echo: bool = True) -> None:
        self.plan: SearchPlan = plan.section("search")
        self.scale = scale
        self.demand = plan.scenario.demand()
        self.root = Path(root).resolve()
        self.configs_dir = Path(configs_dir)
        self.workers = workers or 2
        self.echo = echo

    # -- run specs -----------------------------------------------------------------------------
    def reference_runs(self) -> list[RunSpec]:
        params = {"controller": "max-pressure", "seconds": self.scale.train_episode_s, "demand": "train", **self.demand}
        return [RunSpec(f"{ROOT}/max-pressure/val-seed{s}", "controller", {**params, "seed": s}) for s in self.plan.validation_seeds]

    def trial_runs(self, name: str, params: dict[str, Any], train_seed: int) -> list[RunSpec]:
        """The training of one trial and its validation episodes."""
        train_key = f"{ROOT}/{name}/train"
        settings = {**overrides({**self.plan.fixed, **params}), "validation_every": 0}  # scored after training, not during
        train = RunSpec(
            train_key,
            "train",
            {
                "config": self.plan.base_config,
                "scheme": self.plan.scheme,
                "seed": train_seed,
                "episodes": self.scale.train_episodes,
                "episode_s": self.scale.train_episode_s,
                **self.demand,
                "overrides": settings,
            },
        )
        evals = [
            RunSpec(f"{ROOT}/{name}/val-seed{s}", "evaluate", {"checkpoint": train_key, "seconds": self.scale.train_episode_s, "seed": s, "demand": "train", **self.demand}, (train_key,))
            for s in self.plan.validation_seeds
        ]
        return [train, *evals]

    def _execute(self, runs: list[RunSpec]) -> None:
        status = execute(runs, self.root, self.configs_dir, workers=self.workers, echo=self.echo)
        failed = [k for k, v in status.items() if not v.startswith(("finished", "skipped (finished)"))]
        if failed:
            raise ConfigError(f"search runs did not finish: {', '.join(failed)}; see their run.json, fix the cause and rerun")

    def _summaries(self, keys: list[str]) -> list[dict[str, Any]]:
        return [read_summary(self.root / k / "summary.json") for k in keys]

    def _score(self, name: str) -> tuple[float, list[dict[str, float]]]:
        trial = self._summaries([f"{ROOT}/{name}/val-seed{s}" for s in self.plan.validation_seeds])
        reference = self._summaries([r.key for r in self.reference_runs()])
        keep = ("mean_avg_delay_s", "trip_delay_s", "throughput_veh_h")
        return trial_score(trial, reference, self.plan.throughput_penalty), [{k: float(s[k]) for k in keep} for s in trial]

    # -- the search ------------------------------------------------------------------------------
    def finished_trials(self) -> list[dict[str, Any]]:
        out = []
        for k in range(self.plan.trials):
            path = self.root / ROOT / f"trial-{k:03d}" / "trial.json"
            if not path.is_file():
                break
            out.append(json.loads(path.read_text()))
        return out

    def propose(self, history: list[dict[str, Any]], count: int) -> list[dict[str, Any]]:
        """The next ``count`` trials' settings from the finished ``history`` (deterministic)."""
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        dists = {p: distribution(p, spec) for p, spec in self.plan.space.items()}
        sampler = optuna.samplers.TPESampler(seed=self.plan.sampler_seed + len(history), n_startup_trials=self.plan.startup_trials, multivariate=True)
        study = optuna.create_study(direction="minimize", sampler=sampler)
        for t in history:
            study.add_trial(optuna.trial.create_trial(params=t["params"], distributions=dists, value=t["score"]))
        proposals = []
        for _ in range(count):
            trial = study.ask(dists)
            proposals.append(dict(trial.params))
        return proposals

    def run(self) -> Path:
        """Run (or continue) the whole protocol; return the summary's path."""
        self._execute(self.reference_runs())
        history = self.finished_trials()
        while len(history) < self.plan.trials:
            batch = self.propose(history, min(self.workers, self.plan.trials - len(history)))
            names = [f"trial-{len(history) + i:03d}" for i in range(len(batch))]
            runs = [r for i, (name, params) in enumerate(zip(names, batch)) for r in self.trial_runs(name, params, self.plan.train_seed + len(history) + i)]
            self._execute(runs)
            for i, (name, params) in enumerate(zip(names, batch)):
                score, per_seed = self._score(name)
                record = {"number": len(history), "params": params, "train_seed": self.plan.train_seed + len(history), "score": score, "validation": per_seed}
                write_json(self.root / ROOT / name / "trial.json", record)
                history.append(record)
                if self.echo:
                    print(f"search: {name} score {score:.3f} {params}", flush=True)
        return self.recheck(history)

    def recheck(self, history: list[dict[str, Any]]) -> Path:
        """Train the best trials again with other seeds; choose by the mean score."""
        top = sorted(history, key=lambda t: t["score"])[: self.plan.recheck_top]
        runs = []
        for t in top:
            for s in self.plan.recheck_seeds:
                runs += self.trial_runs(f"trial-{t['number']:03d}/recheck-seed{s}", t["params"], s)
        self._execute(runs)
        rows = []
        for t in top:
            scores = [t["score"]] + [self._score(f"trial-{t['number']:03d}/recheck-seed{s}")[0] for s in self.plan.recheck_seeds]
            rows.append({"trial": t["number"], "first_score": t["score"], "recheck_scores": scores[1:], "mean_score": sum(scores) / len(scores), "params": t["params"]})
        best = min(rows, key=lambda r: r["mean_score"])
        out = self.root / ROOT
        chosen = {**self.plan.fixed, **best["params"]}
        write_json(out / "chosen.json", {"trial": best["trial"], "mean_score": best["mean_score"], "settings": chosen, "overrides": overrides(chosen)})
        return self.write_summary(history, rows, best)

    def write_summary(self, history: list[dict[str, Any]], rows: list[dict[str, Any]], best: dict[str, Any]) -> Path:
        out = self.root / ROOT
        table = [{"trial": t["number"], "train_seed": t["train_seed"], "score": t["score"], **t["params"]} for t in history]
        write_csv(out / "trials.csv", table)
        p = self.plan
        recheck = [{"trial": r["trial"], "first score": r["first_score"], "recheck scores": ", ".join(f"{x:.3f}" for x in r["recheck_scores"]), "mean score": r["mean_score"]} for r in rows]
        text = [
            "# Search for the tuned configuration (validation only)",
            "",
            f"Base `{p.base_config}.toml`, scheme {p.scheme}; {p.trials} trials of {self.scale.train_episodes} training episodes of "
            f"{self.scale.train_episode_s:g} s on the train demand; scored on validation seeds {list(p.validation_seeds)} (train demand) "
            f"against Max Pressure on the same episodes; TPE sampler, seed {p.sampler_seed}, {p.startup_trials} random trials first. "
            "Score = mean over validation seeds of (delay / MP + trip delay / MP) / 2 "
            f"+ {p.throughput_penalty:g} x max(0, 0.99 - throughput / MP); 1.0 is Max Pressure, lower is better.",
            "",
            "Best trials trained again with seeds " + ", ".join(str(s) for s in p.recheck_seeds) + ":",
            "",
            markdown_table(recheck, [(k, k) for k in ("trial", "first score", "recheck scores", "mean score")], digits=3),
            "",
            f"Chosen: trial {best['trial']} (mean score {best['mean_score']:.3f}):",
            "",
            "```toml",
            *[f"{k} = {json.dumps(v)}" for k, v in {**p.fixed, **best["params"]}.items()],
            "```",
            "",
            "All trials: `trials.csv`.",
        ]
        atomic_write_text(out / "summary.md", "\n".join(text) + "\n")
        return out / "summary.md"
