"""Thesis chapter 6 as a run set: policies trained in simulation, moved to a "real" grid.

``experiments/configs/reproduce.toml`` ``[sim2real]`` declares the stand-in for reality (a seeded
reality perturbation of the test demand), the domain randomisation ranges, the PPO training
configuration and the fine-tuning budget. Per seed, :func:`sim2real_runs` gives:

* ``training/sim`` and ``training/randomised``: PPO agents trained in simulation (train demand),
  the second over a reality drawn per episode (domain randomisation);
* ``sim/ppo-test``: the simulation-trained agents on the scheme comparison's test episode, the
  same as ``testing/``'s DQN schemes and controllers (do PPO agents learn?);
* ``sim/<controller>``, ``sim/ppo``: the test demand as simulated, ``real/<controller>``: the same
  episode in "real" (the reality gap);
* ``real/<method>``: zero-shot, real-only and importance-sampled fine-tuning, and
  ``real/randomised`` (domain randomisation, zero-shot), each a curve over 0..R real episodes.

All "real" evaluation episodes of a seed share one SUMO seed
(:func:`~sb3_tsc.runner.sim_to_real.real_evaluation_seed`), so every row compares like with like.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sb3_tsc.reproduce.plan import Plan
from sb3_tsc.reproduce.sim2real_plan import Sim2RealPlan
from sb3_tsc.reproduce.specs import RunSpec, Scale
from sb3_tsc.reproduce.tables import ci95, load_summaries, markdown_table, write_csv
from sb3_tsc.runner.sim_to_real import real_evaluation_seed

ROOT = "sim_to_real"


def describe(scale: Scale, sec: Sim2RealPlan) -> str:
    """The experiment's scale in words."""
    return (
        f"scale '{scale.name}': PPO agents trained {sec.train_episodes_at(scale)} episodes of {scale.train_episode_s:g} s (train demand), "
        f"real episodes of {sec.real_episode_s_at(scale):g} s, R = {sec.real_episodes} real episodes, "
        f"seeds [{', '.join(str(s) for s in scale.seeds)}]"
    )


def sim2real_runs(scale: Scale, sec: Sim2RealPlan, demand: dict[str, Any]) -> list[RunSpec]:
    """Every run of the experiment (see the module's description)."""
    real_s = sec.real_episode_s_at(scale)
    reality, randomise = dict(sec.reality), dict(sec.randomise)
    tuning = {**sec.tuning_budget(), **sec.fine_tune}
    episodes = sec.train_episodes_at(scale)
    runs: list[RunSpec] = []
    for seed, test_seed in sec.pairs_of(scale):
        base = f"{ROOT}/seed{seed}"
        e = real_evaluation_seed(seed)
        train = {"config": sec.config, "scheme": sec.scheme, "seed": seed, "episodes": episodes, "episode_s": scale.train_episode_s, **demand}
        sim_ckpt, dr_ckpt = f"{base}/training/sim", f"{base}/training/randomised"
        runs.append(RunSpec(sim_ckpt, "train", train))
        runs.append(RunSpec(dr_ckpt, "train", {**train, "randomise": randomise}))
        runs.append(RunSpec(f"{base}/sim/ppo-test", "evaluate", {"checkpoint": sim_ckpt, "seconds": scale.eval_episode_s, "seed": test_seed, **demand}, (sim_ckpt,)))
        runs.append(RunSpec(f"{base}/sim/ppo", "evaluate", {"checkpoint": sim_ckpt, "seconds": real_s, "seed": e, **demand}, (sim_ckpt,)))
        for controller in sec.controllers:
            runs.append(RunSpec(f"{base}/sim/{controller}", "controller", {"controller": controller, "seconds": real_s, "seed": e, **demand}))
            runs.append(RunSpec(f"{base}/real/{controller}", "controller", {"controller": controller, "seconds": real_s, "seed": e, "reality": reality, **demand}))
        for method in sec.methods:
            params = {"checkpoint": sim_ckpt, "method": method, "seconds": real_s, "seed": seed, "reality": reality, **tuning, **demand}
            runs.append(RunSpec(f"{base}/real/{method}", "fine-tune", params, (sim_ckpt,)))
        params = {"checkpoint": dr_ckpt, "method": "zero-shot", "seconds": real_s, "seed": seed, "reality": reality, **tuning, **demand}
        runs.append(RunSpec(f"{base}/real/randomised", "fine-tune", params, (dr_ckpt,)))
    return runs


def execute_fine_tune(run: RunSpec, root: Path, scenario_of: Any) -> None:
    """A ``fine-tune`` run: load the trained policies, fine-tune them for "real", write the curve.

    ``scenario_of(params, demand, rows, cols)`` gives the run's scenario (the executor's reading).
    """
    from sb3_tsc.runner import checkpoint_config
    from sb3_tsc.runner.checkpoint import load_learners, load_runner_state, resolve_checkpoint
    from sb3_tsc.runner.config import TrainConfig
    from sb3_tsc.runner.envs import EnvFactory
    from sb3_tsc.runner.sim_to_real import FineTuneConfig, fine_tune

    p = run.params
    ckpt = resolve_checkpoint(root / p["checkpoint"])
    train_cfg = TrainConfig.from_saved(load_runner_state(ckpt)["config"])
    sim = scenario_of({k: v for k, v in p.items() if k != "reality"}, "test", train_cfg.rows, train_cfg.cols)
    real = scenario_of(p, "test", train_cfg.rows, train_cfg.cols)
    env_cfg = checkpoint_config(ckpt, scenario=sim, env={"episode_s": p["seconds"], "seed": real_evaluation_seed(p["seed"])}).env
    factory = EnvFactory()
    probe = factory.evaluation(train_cfg, sim, env_cfg, root / run.key / "spaces")
    spaces = {a: (probe.observation_space(a), probe.action_space(a)) for a in probe.possible_agents}
    probe.close()
    models = load_learners(ckpt, spaces, load_buffers=False)
    policies = {a: m.policy for a, m in models.items()}
    config = FineTuneConfig.from_dict({"method": p["method"], "seed": p["seed"], "real_episodes": p["real_episodes"], "sim_episodes": p["sim_episodes"], **{k: v for k, v in p.items() if k in FineTuneConfig.__dataclass_fields__ and k not in ("method", "seed", "real_episodes", "sim_episodes")}})
    fine_tune(policies, train_cfg, sim, real, env_cfg, config, root / run.key, factory)


# -- the report --------------------------------------------------------------------------------

QUANTITIES = (("mean_avg_delay_s", "delay (s)"), ("trip_delay_s", "trip delay (s)"), ("throughput_veh_h", "throughput (veh/h)"))


Points = dict[tuple[str, str], dict[str, dict[str, Any]]]
"""(row name, real episodes used or ``"-"``) -> seed folder name -> that run's point or summary."""


def seed_points(root: Path, seeds: tuple[int, ...], methods: list[str], controllers: list[str]) -> Points:
    """Every seed's runs by row: each method after 0..R real episodes (its curve), the controllers
    in "real" and in simulation, and the PPO agents in simulation."""
    found: Points = {}
    for seed in seeds:
        base = root / ROOT / f"seed{seed}"
        for method in [*methods, "randomised"]:
            path = base / "real" / method / "curve.json"
            for point in json.loads(path.read_text())["curve"] if path.is_file() else []:
                found.setdefault((method, str(point["real_episodes"])), {})[f"seed{seed}"] = point
        for world in ("real", "sim"):
            for controller in [*controllers, *(["ppo"] if world == "sim" else [])]:
                for summary in load_summaries([base / world / controller]):
                    found.setdefault((f"{controller} ({world})", "-"), {})[f"seed{seed}"] = summary
    return found


def curve_rows(root: Path, seeds: tuple[int, ...], methods: list[str], controllers: list[str]) -> list[dict[str, Any]]:
    """Rows of the curves table: every method after 0..R real episodes, the controllers in "real"
    and in simulation; mean and 95 % interval over the seeds of each quantity."""
    rows = []
    for (name, episodes), by_seed in seed_points(root, seeds, methods, controllers).items():
        row: dict[str, Any] = {"controller": name, "real_episodes": episodes, "seeds": len(by_seed)}
        for key, _label in QUANTITIES:
            mean, half, _n = ci95(s[key] for s in by_seed.values())
            row[key], row[f"{key}_ci95"] = mean, half
        rows.append(row)
    return rows


SIMULATION_ROWS = {
    "PPO agents (sim/ppo-test)": "{root}/seed{seed}/sim/ppo-test",
    "Max Pressure": "testing/controllers/max-pressure/seed{test_seed}",
    "fixed time": "testing/controllers/fixed-time/seed{test_seed}",
    "random": "testing/controllers/random/seed{test_seed}",
    "IDQL, tuned": "testing/tuned/idql/seed{test_seed}",
    "S2R2L, tuned": "testing/tuned/s2r2l/seed{test_seed}",
    "IDQL, thesis config": "testing/thesis/idql/seed{test_seed}",
    "S2R2L, thesis config": "testing/thesis/s2r2l/seed{test_seed}",
}
"""Rows of the simulation table: the PPO agents (by training seed) beside the scheme comparison's
runs of the same test episodes (``testing/``, by test seed, where present)."""


def simulation_rows(root: Path, pairs: tuple[tuple[int, int], ...]) -> list[dict[str, Any]]:
    """Do the PPO agents learn? Their test episodes beside the DQN schemes' and the controllers'
    (``pairs``: training seed, and the test seed its test episode runs on)."""
    rows = []
    for name, pattern in SIMULATION_ROWS.items():
        summaries = load_summaries(root / pattern.format(root=ROOT, seed=seed, test_seed=test) for seed, test in pairs)
        if not summaries:
            continue
        row: dict[str, Any] = {"controller": name, "seeds": len(summaries)}
        for key, _label in QUANTITIES:
            row[key], row[f"{key}_ci95"], _n = ci95(s[key] for s in summaries)
        rows.append(row)
    return rows


def change_rows(points: Points, methods: list[str], real_episodes: int) -> list[dict[str, Any]]:
    """Changes in percent paired by seed, with uncorrected 95 % intervals: every fine-tuning point
    and the randomised agents against the zero-shot agents, the zero-shot agents, fixed time and
    random against Max Pressure in "real", and the PPO agents against Max Pressure in simulation.

    Parameters
    ----------
    points:
        :func:`seed_points`.
    methods:
        The fine-tuning methods (``zero-shot`` among them).
    real_episodes:
        R, the last curve point.
    """
    from sb3_tsc.reproduce.paired import paired_changes, t_test, values_of

    zero_shot = ("zero-shot", "0")
    pairs = [((m, str(r)), zero_shot) for m in methods if m != "zero-shot" for r in range(1, real_episodes + 1)]
    pairs += [(("randomised", "0"), zero_shot), (zero_shot, ("max-pressure (real)", "-")), (("fixed-time (real)", "-"), ("max-pressure (real)", "-"))]
    pairs += [(("random (real)", "-"), ("max-pressure (real)", "-")), (("ppo (sim)", "-"), ("max-pressure (sim)", "-"))]
    rows = []
    for name, baseline in pairs:
        if name not in points or baseline not in points:
            continue
        row: dict[str, Any] = {"compared": _row_label(name), "against": _row_label(baseline)}
        for key, _label in QUANTITIES:
            test = t_test(paired_changes(values_of(points[name], key), values_of(points[baseline], key)).values())
            row["seeds"] = int(test["n"])
            row[key] = f"{test['pct']:+.1f} % [{test['low']:+.1f}, {test['high']:+.1f}]"
        rows.append(row)
    return rows


def _row_label(row: tuple[str, str]) -> str:
    """``importance after 1`` for a curve point, the name alone for a controller's row."""
    name, episodes = row
    return name if episodes == "-" else f"{name} after {episodes}"


def report_sim2real(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    """``sim_to_real/curves.csv``, ``curves.md``, ``curves.png``, ``changes.md`` and
    ``ppo_in_simulation.md`` from the finished runs."""
    sec = plan.sim2real
    if sec is None:
        return []
    seeds = sec.seeds_of(scale)
    rows = curve_rows(root, seeds, list(sec.methods), list(sec.controllers))
    if not rows:
        return []
    out = root / ROOT
    sim_rows = simulation_rows(root, sec.pairs_of(scale))
    if sim_rows:
        columns = [("controller", "controller"), ("seeds", "seeds")]
        for key, label in QUANTITIES:
            columns += [(key, label), (f"{key}_ci95", "+-")]
        sim_md = out / "ppo_in_simulation.md"
        sim_md.parent.mkdir(parents=True, exist_ok=True)
        sim_md.write_text(f"# PPO agents in simulation, on the scheme comparison's test episodes ({describe(scale, sec)}; the test episodes of {scale.eval_episode_s:g} s)\n\n" + markdown_table(sim_rows, columns) + "\n")
    columns = [("controller", "controller"), ("real_episodes", "real episodes used"), ("seeds", "seeds")]
    for key, label in QUANTITIES:
        columns += [(key, label), (f"{key}_ci95", "+-")]
    written = [write_csv(out / "curves.csv", rows), *([out / "ppo_in_simulation.md"] if sim_rows else [])]
    md = out / "curves.md"
    md.write_text(f"# Policies trained in simulation, in \"real\" ({describe(scale, sec)})\n\n" + markdown_table(rows, columns) + "\n")
    written.append(md)
    written.append(_figure(rows, out / "curves.png"))
    changes = change_rows(seed_points(root, seeds, list(sec.methods), list(sec.controllers)), list(sec.methods), sec.real_episodes)
    if changes:
        columns = [("compared", "compared"), ("against", "against"), ("seeds", "seeds"), *QUANTITIES]
        title = f"# Changes paired by seed, mean and uncorrected 95 % interval ({describe(scale, sec)})"
        (out / "changes.md").write_text(f"{title}\n\n" + markdown_table(changes, columns) + "\n")
        written.append(out / "changes.md")
    return written


def _figure(rows: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(QUANTITIES), figsize=(13, 3.8))
    curves = sorted({r["controller"] for r in rows if r["real_episodes"] != "-"})
    for ax, (key, label) in zip(axes, QUANTITIES):
        for name in curves:
            points = sorted((int(r["real_episodes"]), r[key], r[f"{key}_ci95"]) for r in rows if r["controller"] == name and r["real_episodes"] != "-")
            x, y, e = zip(*points)
            ax.errorbar(x, y, yerr=[0 if v != v else v for v in e], marker="o", capsize=3, label=name)
        for r in rows:
            if r["controller"].endswith("(real)"):
                ax.axhline(r[key], ls="--", lw=1, color="grey")
                ax.annotate(r["controller"], (0, r[key]), fontsize=7, color="grey", va="bottom")
        ax.set_xlabel("real episodes used")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    fig.suptitle('"Real" delay, trip delay and throughput against the real episodes used (mean, 95 % interval over seeds)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
