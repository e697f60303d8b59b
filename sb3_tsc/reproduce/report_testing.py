"""The scheme comparison on the test demand: thesis Tables 4 and 5, Figs. 18 and 19, the
summary and the headline (``testing/``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.metrics import atomic_write_text
from sb3_tsc.reproduce.figures import CONTROLLERS, SCHEMES, SERIES, pyplot, save_figure, seed_dirs
from sb3_tsc.reproduce.headline import report_headline
from sb3_tsc.reproduce.paired import held_description, seed_label
from sb3_tsc.reproduce.plan import Plan
from sb3_tsc.reproduce.specs import Scale
from sb3_tsc.reproduce.tables import METRICS, ci95, intersection_table, load_summaries, markdown_table, mean_spread, read_metrics_csv, thesis_table, write_csv


def testing_folders(root: Path, config: str) -> dict[str, list[Path]]:
    """Controller or scheme -> its finished test runs (seed folders) for ``config``."""
    folders = {c: seed_dirs(root / "testing" / "controllers" / c) for c in CONTROLLERS}
    folders.update({s: seed_dirs(root / "testing" / config / s) for s in SCHEMES})
    finished = {name: [d for d in dirs if (d / "summary.json").is_file()] for name, dirs in folders.items()}
    return {name: dirs for name, dirs in finished.items() if dirs}


def testing_groups(root: Path, config: str) -> dict[str, list[dict[str, Any]]]:
    """Controller or scheme -> the summaries of its finished test runs for ``config``."""
    return {name: load_summaries(dirs) for name, dirs in testing_folders(root, config).items()}


def report_testing(root: Path, scale: Scale, plan: Plan, section: str = "testing") -> list[Path]:
    """Tables 4 and 5, Figs. 18 and 19, the summary and the headline of the configs of the plan's
    ``section`` (``testing`` or ``fullscale``)."""
    written: list[Path] = []
    out = root / "testing"
    summary_rows = []
    sec = getattr(plan, section)
    configs = list(sec.configs) if sec is not None else []
    held: set[str] = set()  # the seed folders the summary holds
    for config in configs:
        folders = testing_folders(root, config)
        groups = {name: load_summaries(dirs) for name, dirs in folders.items()}
        if not any(s in groups for s in SCHEMES):
            continue
        held |= {d.name for dirs in folders.values() for d in dirs}
        for name, runs in groups.items():
            row: dict[str, Any] = {"config": config if name in SCHEMES else "-", "controller": name, "seeds": len(runs)}
            row["test_seeds"] = seed_label(d.name for d in folders[name])
            for key, _label in METRICS:
                row[key], row[f"{key}_sd"], _n = mean_spread(r[key] for r in runs)
            if not (name in CONTROLLERS and any(r["controller"] == name for r in summary_rows)):
                summary_rows.append(row)
        for quantity, table, ref_file, ref_suffix in (
            ("delay_s", "table4_delay", "thesis_table4_delay.csv", "delay_s"),
            ("queue_veh", "table5_queue", "thesis_table5_queue.csv", "queue_veh"),
        ):
            if "max-pressure" not in groups:
                continue
            cols = ["max-pressure", *[s for s in SCHEMES if s in groups]]
            rows = intersection_table({k: groups[k] for k in cols}, quantity)
            ref = thesis_table(ref_file)
            for row in rows:
                r = ref.get(row["intersection"])
                if r:
                    mp = float(r[f"mp_{ref_suffix}"])
                    for s in SCHEMES:
                        row[f"thesis_{s}_vs_mp_pct"] = (mp - float(r[f"{s}_{ref_suffix}"])) / mp * 100.0
            written.append(write_csv(out / f"{table}_{config}.csv", rows))
            shown = [{**row, **{c: _with_ci(row, c) for c in cols}} for row in rows]
            columns = [("intersection", "")] + [(c, c.upper() if c in SCHEMES else "MP") for c in cols]
            columns += [(f"{s}_vs_max-pressure_pct", f"{s.upper()} vs MP %") for s in SCHEMES if s in groups]
            columns += [(f"thesis_{s}_vs_mp_pct", f"thesis {s.upper()} vs MP %") for s in SCHEMES]
            unit = "s/veh" if quantity == "delay_s" else "veh"
            head = (
                f"# {'Table 4: intersection-level average delay' if quantity == 'delay_s' else 'Table 5: intersection-level average queue'} "
                f"({unit}), config '{config}'\n\nMean ± 95 % CI (Student t) over the test seeds; "
                f"{held_description(scale, (d.name for c in cols for d in folders[c]))}. "
                "% improvement = (MP - scheme) / MP x 100 of the means, positive = better than Max Pressure.\n\n"
            )
            md = out / f"{table}_{config}.md"
            atomic_write_text(md, head + markdown_table(shown, columns))
            written.append(md)
        written += _figure_testing(root, config, folders, held_description(scale, {d.name for dirs in folders.values() for d in dirs}))
    if summary_rows:
        written += _write_summary(out, summary_rows, held_description(scale, held))
    written += report_headline(root, scale, configs)
    return written


def _write_summary(out: Path, rows: list[dict[str, Any]], described: str) -> list[Path]:
    """``summary.csv`` and ``summary.md`` of every controller's test runs; ``described``: the scale
    and the seeds held, in words."""
    columns = [("config", "config"), ("controller", "controller"), ("seeds", "seeds"), ("test_seeds", "test seeds")]
    for key, label in METRICS:
        columns += [(key, label), (f"{key}_sd", "sd")]
    md = out / "summary.md"
    atomic_write_text(md, f"# Test demand, whole episode: mean and sd over seeds\n\n{described}\n\n" + markdown_table(rows, columns))
    return [write_csv(out / "summary.csv", rows), md]


def _with_ci(row: dict[str, Any], name: str) -> str:
    """``mean ± half-width`` of one column of an intersection table (mean alone for one seed)."""
    mean, half = row[name], row.get(f"{name}_ci95", float("nan"))
    if math.isnan(mean):
        return "n/a"
    return f"{mean:.1f} ± {half:.1f}" if math.isfinite(half) else f"{mean:.1f}"


def _moving_mean(y: np.ndarray, k: int) -> np.ndarray:
    """Centred moving mean over ``k`` points; the window shrinks at the ends (no zero padding)."""
    window = np.ones(max(1, min(k, len(y))))
    return np.convolve(np.nan_to_num(y), window, mode="same") / np.convolve(np.isfinite(y).astype(float), window, mode="same")


def _mean_series(folders: list[Path], column: str) -> tuple[np.ndarray, np.ndarray] | None:
    # only finished runs (with a summary), as in the tables
    series = [read_metrics_csv(f / "metrics.csv") for f in folders if (f / "summary.json").is_file()]
    if not series:
        return None
    n = min(len(s["time_s"]) for s in series)
    return series[0]["time_s"][:n], np.nanmean([s[column][:n] for s in series], axis=0)


def _smoothed_band(folders: list[Path], column: str, window_s: float = 300.0) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Time, mean over seeds of each seed's moving mean, and the 95 % CI half-width at each time."""
    series = [read_metrics_csv(f / "metrics.csv") for f in folders if (f / "summary.json").is_file()]
    if not series:
        return None
    n = min(len(s["time_s"]) for s in series)
    t = series[0]["time_s"][:n]
    k = max(1, int(window_s / max(1.0, t[1] - t[0]))) if n > 1 else 1
    smooth = np.array([_moving_mean(s[column][:n], k) for s in series])
    half = np.array([ci95(smooth[:, i])[1] for i in range(n)]) if len(series) > 1 else np.full(n, np.nan)
    return t, smooth.mean(axis=0), half


def _figure_testing(root: Path, config: str, folders: dict[str, list[Path]], described: str) -> list[Path]:
    """Figs. 18 and 19 of ``config`` from the finished test runs in ``folders``; ``described``: the
    scale and the seeds held, in words."""
    plt = pyplot()
    written = []
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for ax, (column, label) in zip(axes, SERIES):
        for name, dirs in folders.items():
            got = _smoothed_band(dirs, column)  # 5-minute moving mean to make the periods readable
            if got is not None:
                t, y, half = got
                (line,) = ax.plot(t, y, label=name, lw=1)
                if np.isfinite(half).any():
                    ax.fill_between(t, y - half, y + half, color=line.get_color(), alpha=0.15, lw=0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=5, fontsize=8)
    axes[-1].set_xlabel("simulated time (s)")
    written.append(
        save_figure(
            fig,
            f"Test demand: three metrics over the episode (config '{config}', mean over seeds)",
            described + "; 300 s moving mean; bands: 95 % CI over seeds",
            root / "testing" / f"fig18_test_timeseries_{config}.png",
        )
    )

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, name in zip(axes, ("s2r2l", "max-pressure")):
        if name not in folders:
            continue
        for column, label in SERIES:
            got = _mean_series(folders[name], column)
            if got is None:
                continue
            t, y = got
            lo, hi = np.nanmin(y), np.nanmax(y)
            ax.plot(t, (y - lo) / (hi - lo) if hi > lo else y * 0, label=label, lw=1)
        ax.set_title(name)
        ax.set_xlabel("simulated time (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("normalised to [0, 1]")
    axes[0].legend(fontsize=8)
    written.append(
        save_figure(
            fig,
            f"Normalised metrics of S2R2L and Max Pressure on the test demand (config '{config}')",
            described,
            root / "testing" / f"fig19_normalised_{config}.png",
        )
    )
    return written
