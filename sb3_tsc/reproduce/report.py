"""Tables (CSV and Markdown) and figures (PNG) of the reproduced experiments.

Every figure's caption states the scale it was run at. Experiments with no finished runs are
skipped, so the report can be written at any point of an interrupted sweep. The scheme
comparison's tables and figures are in :mod:`sb3_tsc.reproduce.report_testing`.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.metrics import atomic_write_text
from sb3_tsc.reproduce.calibration import report_calibration
from sb3_tsc.reproduce.figures import CONTROLLERS, SCHEMES, SERIES, pyplot, save_figure, seed_dirs
from sb3_tsc.reproduce.networks import report_networks
from sb3_tsc.reproduce.paired import held_description, seed_label
from sb3_tsc.reproduce.plan import Plan
from sb3_tsc.reproduce.report_testing import report_testing
from sb3_tsc.reproduce.resco_report import report_resco
from sb3_tsc.reproduce.resco_search import report_resco_search
from sb3_tsc.reproduce.runsets import ALL_ORDER, Scale
from sb3_tsc.reproduce.sim2real import report_sim2real
from sb3_tsc.reproduce.tables import load_summaries, markdown_table, mean_spread, read_episodes_csv, read_metrics_csv, thesis_table, write_csv
from sb3_tsc.reproduce.weights_table import report_weight_changes, weight_seed_dirs


# -- training (Fig. 17) --------------------------------------------------------------------------------


def report_training(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    from scipy import stats

    plt = pyplot()
    written = []
    for config in plan.training.configs if plan.training is not None else ():
        curves: dict[str, list[dict[str, np.ndarray]]] = {}
        held: set[str] = set()
        for scheme in SCHEMES:
            folders = [d for d in seed_dirs(root / "training" / config / scheme) if (d / "episodes.csv").is_file()]
            read = {d.name: r for d in folders if (r := read_episodes_csv(d / "episodes.csv"))}
            if read:
                curves[scheme] = list(read.values())
                held |= set(read)  # the training seeds the figure holds
        if not curves:
            continue
        fig, grid = plt.subplots(2, 3, figsize=(14, 8))
        axes = grid[0]
        rows = []
        for ax, (column, label) in zip(axes, (("mean_avg_delay_s", "average delay (s)"), ("mean_queue_veh", "queued vehicles"), ("mean_fuel_ml_s", "fuel rate (ml/s)"))):
            for scheme, runs in curves.items():
                n_ep = min(len(r["episode"]) for r in runs)
                y = np.array([r[column][:n_ep] for r in runs])
                mean = y.mean(axis=0)
                x = np.arange(1, n_ep + 1)
                ax.plot(x, mean, label=f"{scheme} ({len(runs)} seeds)")
                if len(runs) > 1:
                    half = stats.t.ppf(0.975, len(runs) - 1) * y.std(axis=0, ddof=1) / math.sqrt(len(runs))
                    ax.fill_between(x, mean - half, mean + half, alpha=0.2)
                for e in range(n_ep):
                    rows.append({"config": config, "scheme": scheme, "episode": e + 1, "metric": column, "mean": float(mean[e]), "sd": float(y[:, e].std(ddof=1)) if len(runs) > 1 else 0.0, "seeds": len(runs)})
            ax.set_xlabel("training episode")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        rows += _validation_panels(grid[1], curves, root, config)
        path = save_figure(
            fig,
            f"Training on the train demand (config '{config}'): mean over seeds, 95 % t confidence band; "
            "below: greedy validation episodes beside the baselines on the same episodes",
            held_description(scale, held, tested=False),
            root / "training" / f"fig17_training_{config}.png",
        )
        written += [path, write_csv(root / "training" / f"curves_{config}.csv", rows)]
    return written


VALIDATION_PANELS = (("val_avg_delay_s", "mean_avg_delay_s", "validation delay (s)"), ("val_trip_delay_s", "trip_delay_s", "validation trip delay (s)"), ("val_throughput_veh_h", "throughput_veh_h", "validation throughput (veh/h)"))


def _validation_panels(axes, curves: dict[str, list[dict[str, np.ndarray]]], root: Path, config: str) -> list[dict[str, Any]]:
    """Validation metrics of each scheme at its validated episodes (mean over seeds), and every
    baseline on the same validation episodes as a horizontal line."""
    rows = []
    baselines = {c: load_summaries(seed_dirs(root / "training" / "controllers" / c)) for c in CONTROLLERS}
    episodes = max(min(len(r["episode"]) for r in runs) for runs in curves.values())
    for ax, (column, summary_key, label) in zip(axes, VALIDATION_PANELS):
        for scheme, runs in curves.items():
            if column not in runs[0]:
                continue
            n_ep = min(len(r["episode"]) for r in runs)
            y = np.array([r[column][:n_ep] for r in runs], dtype=float)
            done = np.isfinite(y).all(axis=0)
            if done.any():
                x = np.arange(1, n_ep + 1)[done]
                ax.plot(x, y[:, done].mean(axis=0), marker="o", label=scheme)
                rows += [{"config": config, "scheme": scheme, "episode": int(e), "metric": column, "mean": float(v), "sd": float("nan"), "seeds": len(runs)} for e, v in zip(x, y[:, done].mean(axis=0))]
        for controller, summaries in baselines.items():
            if summaries:
                value = float(np.mean([s[summary_key] for s in summaries]))
                ax.axhline(value, ls="--", lw=1, color={"max-pressure": "k", "max-pressure-lane": "tab:purple", "fixed-time": "tab:gray", "random": "tab:red"}[controller], label=f"{controller} ({len(summaries)} seeds)")
                rows.append({"config": config, "scheme": controller, "episode": 0, "metric": column, "mean": value, "sd": float("nan"), "seeds": len(summaries)})
        ax.set_xlim(0.5, episodes + 0.5)
        ax.set_xlabel("training episode")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    return rows


# -- weights (Fig. 16) ---------------------------------------------------------------------------------


def report_weights(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    sec = plan.weights
    if sec is None:
        return []
    plt = pyplot()
    written = []
    for config in sec.configs:
        data, rows = {}, []
        for n in sec.self_weights:
            dirs = [d / "test" for d in weight_seed_dirs(root, config, n)]
            if dirs:
                data[n] = _weight_row(rows, dirs, {"controller": "s2r2l", "self_weight": n})
        if not data:
            continue
        seeds = {d.name for n in data for d in weight_seed_dirs(root, config, n)}
        described = held_description(scale, seeds)
        for controller in sec.controllers:  # the same test episodes under the baselines
            dirs = [d for d in seed_dirs(root / "testing" / "controllers" / controller) if d.name in seeds and (d / "summary.json").is_file()]
            if dirs:
                _weight_row(rows, dirs, {"controller": controller, "self_weight": None})
        fig, axes = plt.subplots(1, 3, figsize=(15, 4))
        labels = [f"{n:g}" for n in data]
        for ax, (column, label) in zip(axes, SERIES):
            ax.boxplot([data[n][column] for n in data], showfliers=False)
            ax.set_xticks(range(1, len(labels) + 1), labels)
            ax.set_xlabel("self weight n")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        path = save_figure(
            fig,
            f"S2R2L with different self weights on the test demand (config '{config}'): metrics over the episode",
            described + "; boxes: quartiles of the per-control-step values, whiskers 1.5 IQR, no outliers",
            root / "weights" / f"fig16_weights_{config}.png",
        )
        columns = [("controller", "controller"), ("self_weight", "n"), ("seeds", "seeds"), ("test_seeds", "test seeds")]
        columns += [(f"{c}_median", f"{l} median") for c, l in SERIES]
        columns += [("throughput_veh_h", "throughput (veh/h)"), ("dropped", "dropped")]
        md = root / "weights" / f"weights_{config}.md"
        atomic_write_text(md, f"# S2R2L self weight sweep, config '{config}'\n\n{described}\n\n" + markdown_table(rows, columns, digits=2))
        written += [path, write_csv(root / "weights" / f"weights_{config}.csv", rows), md]
        written += report_weight_changes(root, scale, config, sec.self_weights)
    return written


def _weight_row(rows: list[dict[str, Any]], dirs: list[Path], label: dict[str, Any]) -> dict[str, np.ndarray]:
    """Append the quartiles of the per-step series of the test episodes in ``dirs``; return the series."""
    series = [read_metrics_csv(d / "metrics.csv") for d in dirs]
    data = {c: np.concatenate([s[c] for s in series]) for c, _l in SERIES}
    summaries = load_summaries(dirs)
    row = {**label, "seeds": len(dirs), "test_seeds": seed_label(d.parent.name if d.name == "test" else d.name for d in dirs)}
    for c, _l in SERIES:
        q1, med, q3 = np.nanpercentile(data[c], [25, 50, 75])
        row[f"{c}_median"], row[f"{c}_q1"], row[f"{c}_q3"] = float(med), float(q1), float(q3)
    row["throughput_veh_h"] = mean_spread(s["throughput_veh_h"] for s in summaries)[0]
    row["dropped"] = mean_spread(s["dropped"] for s in summaries)[0]
    rows.append(row)
    return data


# -- sensitivity (Table 6) -----------------------------------------------------------------------------


def report_sensitivity(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    sec = plan.sensitivity
    if sec is None:
        return []
    ref = thesis_table("thesis_table6_max_green.csv")
    rows, held = [], set()
    for config in sec.configs:
        for g in sec.max_green_s:
            for name, base in [("s2r2l", root / "sensitivity" / config / "s2r2l")] + [
                (c, root / "sensitivity" / "controllers" / c) for c in sec.controllers
            ]:
                done = [d for d in seed_dirs(base) if (d / f"max_green_{g:g}" / "summary.json").is_file()]
                runs = load_summaries(d / f"max_green_{g:g}" for d in done)
                if not runs:
                    continue
                held |= {d.name for d in done}
                row: dict[str, Any] = {"config": config if name == "s2r2l" else "-", "controller": name, "max_green_s": g, "seeds": len(runs)}
                row["test_seeds"] = seed_label(d.name for d in done)
                for key in ("mean_avg_delay_s", "mean_queue_veh", "mean_fuel_ml_s", "throughput_veh_h", "dropped"):
                    row[key] = mean_spread(r[key] for r in runs)[0]
                t = ref.get(f"{'max_pressure' if name == 'max-pressure' else name}@{g:g}")
                if t:
                    row["thesis_delay_s"], row["thesis_queue_veh"], row["thesis_fuel_ml_s"] = (
                        float(t["avg_delay_s"]), float(t["network_queue_veh"]), float(t["fuel_ml_s"])
                    )
                if not any(r["controller"] == name and r["max_green_s"] == g and name != "s2r2l" for r in rows):
                    rows.append(row)
    if not rows:
        return []
    columns = [("config", "config"), ("controller", "controller"), ("max_green_s", "max green (s)"), ("seeds", "seeds"), ("test_seeds", "test seeds"),
               ("mean_avg_delay_s", "avg delay (s)"), ("mean_queue_veh", "queue (veh)"), ("mean_fuel_ml_s", "fuel (ml/s)"),
               ("throughput_veh_h", "throughput (veh/h)"), ("dropped", "dropped"),
               ("thesis_delay_s", "thesis delay"), ("thesis_queue_veh", "thesis queue"), ("thesis_fuel_ml_s", "thesis fuel")]
    md = root / "sensitivity" / "table6_max_green.md"
    head = f"# Table 6: maximum green sensitivity on the test demand\n\n{held_description(scale, held)}\n\n"
    atomic_write_text(md, head + markdown_table(rows, columns))
    return [write_csv(root / "sensitivity" / "table6_max_green.csv", rows), md]


# -- t-SNE (Fig. 20) -----------------------------------------------------------------------------------


def report_tsne(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    from sklearn.manifold import TSNE

    plt = pyplot()
    written = []
    for config in plan.tsne.configs if plan.tsne is not None else ():
        for seed_dir in seed_dirs(root / "tsne" / config / "s2r2l"):
            path = seed_dir / "activations.npz"
            if not path.is_file():
                continue
            data = np.load(path)
            agents = sorted({k.split("/")[0] for k in data.files})
            rows = sorted({a[1] for a in agents})
            cols = sorted({a[2] for a in agents})
            fig, axes = plt.subplots(len(rows), len(cols), figsize=(3 * len(cols), 3 * len(rows)), squeeze=False)
            for agent in agents:
                ax = axes[rows.index(agent[1])][cols.index(agent[2])]
                x, stage = data[f"{agent}/features"], data[f"{agent}/stage"]
                emb = TSNE(n_components=2, perplexity=min(30.0, max(5.0, (len(x) - 1) / 3)), random_state=0, init="pca").fit_transform(x)
                for k, colour in ((0, "tab:blue"), (1, "tab:orange")):
                    sel = stage == k
                    ax.scatter(emb[sel, 0], emb[sel, 1], s=3, c=colour, label=f"stage {k}")
                ax.set_title(agent, fontsize=9)
                ax.set_xticks([])
                ax.set_yticks([])
            axes[0][0].legend(fontsize=7, markerscale=3)
            written.append(
                save_figure(
                    fig,
                    f"t-SNE of first-layer activations of the S2R2L agents on the test demand ({config}, {seed_dir.name}), coloured by chosen stage",
                    held_description(scale, [seed_dir.name]),
                    root / "tsne" / f"fig20_tsne_{config}_{seed_dir.name}.png",
                    dpi=100,
                )
            )
    return written


REPORTS = {
    "calibration": report_calibration,
    "testing": report_testing,
    "fullscale": functools.partial(report_testing, section="fullscale"),
    "training": report_training,
    "weights": report_weights,
    "sensitivity": report_sensitivity,
    "tsne": report_tsne,
    "networks": report_networks,
    "sim2real": report_sim2real,
    "resco": report_resco,
    "resco-search": report_resco_search,
}


def write_reports(experiments: list[str], root: Path, scale: Scale, plan: Plan) -> list[Path]:
    """Write the tables and figures of ``experiments`` from the runs finished under ``root``."""
    names = list(ALL_ORDER) if "all" in experiments else experiments
    written: list[Path] = []
    for name in names:
        written += REPORTS[name](Path(root), scale, plan)
    return written
