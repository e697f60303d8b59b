"""The table of ``reproduce resco``: every controller and learner per map, beside RESCO's published numbers.

Per map, a row per rule-based controller and per learner (a configuration's ``best/`` learners
and its final ones): trip delay, mean and Student-t 95 % interval over the test seeds (a
learner's value at a test seed is the mean over its training seeds), throughput and the
vehicles still waiting to enter at the end (means over the same runs). Learners also get
"RESCO's statistic", the lowest point of the validation trip-delay curve averaged over training
seeds, and their training wall time. Every number is read from the run folders; the published
ones from ``experiments/reference/resco_published.csv``.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.metrics import atomic_write_text
from sb3_tsc.reproduce.plan import Plan
from sb3_tsc.reproduce.resco import ROOT, TESTS, controller_key, test_key, train_key
from sb3_tsc.reproduce.resco_search import chosen_candidate
from sb3_tsc.reproduce.specs import Scale
from sb3_tsc.reproduce.tables import REFERENCE, ci95, load_summaries, markdown_table, read_episodes_csv, write_csv

PUBLISHED = REFERENCE / "resco_published.csv"
LEARNERS = ("IDQN", "IPPO", "MPLight", "FMA2C")
"""RESCO's learners among the published columns (the others are its rule-based controllers)."""
COUNTERPARTS = {"fixed-time": "Fixed", "max-pressure-lane": "MaxPressure", "max-wave": "Greedy"}
"""Our controller nearest to each of RESCO's (RESCO's Fixed runs plans of its own per map)."""
WITHIN = 0.10  # lane Max Pressure "within 10 %" of RESCO's Greedy: at most 10 % above it


def published(path: Path = PUBLISHED) -> dict[str, dict[str, float | None]]:
    """Map -> RESCO's column -> trip delay in s (None: not given, ``-``); a map whose cells are all
    empty is left out (RESCO publishes those maps' results only in a figure)."""
    if not path.is_file():
        return {}
    with path.open() as f:
        rows = list(csv.DictReader(f))
    out = {}
    for row in rows:
        cells = {k: v.strip() for k, v in row.items() if k != "map"}
        if any(cells.values()):
            out[row["map"]] = {k: None if v in ("", "-") else float(v) for k, v in cells.items()}
    return out


def _json(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text()) if path.is_file() else {}


def _stats(row: dict[str, Any], per_seed: list[float], summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """``row`` with the trip delay's mean and 95 % half-width over ``per_seed``, and means of the summaries."""
    row["trip_delay_s"], row["trip_delay_ci95"], row["test_seeds"] = ci95(per_seed)
    row["runs"] = len(summaries)
    for key in ("throughput_veh_h", "trips_waiting_to_enter", "dropped"):
        row[key] = float(np.mean([float(s.get(key, 0)) for s in summaries]))
    return row


def controller_rows(root: Path, m: str, sec: Any, refs: dict[str, float | None]) -> list[dict[str, Any]]:
    """One row per controller of ``[resco]`` with test runs on map ``m``."""
    rows = []
    for controller in sec.controllers:
        summaries = load_summaries(root / controller_key(m, controller, k) for k in sec.test_seeds)
        if summaries:
            name = COUNTERPARTS.get(controller)
            row = {"map": m, "controller": controller, "kind": "controller", "resco": name or "", "published_s": refs.get(name) if name else None}
            rows.append(_stats(row, [float(s["trip_delay_s"]) for s in summaries], summaries))
    return rows


def validation_curve(root: Path, m: str, config: str, seeds: tuple[int, ...]) -> tuple[float, int | None, int]:
    """The lowest point of the validation trip delay averaged over training seeds: (value, episodes
    trained when validated, training seeds averaged); NaN and None when no episode was validated by all."""
    curves = [read_episodes_csv(root / train_key(m, config, s) / "episodes.csv") for s in seeds]
    curves = [c for c in curves if c and "val_trip_delay_s" in c]
    if not curves:
        return float("nan"), None, 0
    n = min(len(c["val_trip_delay_s"]) for c in curves)
    values = np.array([c["val_trip_delay_s"][:n] for c in curves])
    done = np.isfinite(values).all(axis=0)
    if not done.any():
        return float("nan"), None, len(curves)
    mean = np.where(done, values.mean(axis=0), np.inf)
    best = int(np.argmin(mean))
    return float(mean[best]), int(curves[0]["episode"][best]) + 1, len(curves)  # the column counts episodes from 0


def episodes_wall_s(root: Path, m: str, config: str, seed: int) -> float | None:
    """The summed ``wall_s`` of a training's episodes (episodes.csv): its simulation and learning
    over every part of a resumed training, validation and checkpoints excluded; None if unknown."""
    rows = read_episodes_csv(root / train_key(m, config, seed) / "episodes.csv")
    walls = np.asarray(rows.get("wall_s", []) if rows else [], dtype=float)
    return float(walls.sum()) if walls.size and np.isfinite(walls).all() else None


def learner_label(train: dict[str, Any]) -> str:
    """RESCO's name for a training's learners (IDQN, IPPO), read from its saved configuration."""
    if train.get("learners") != "independent":
        return ""
    return {"dqn": "IDQN", "ppo": "IPPO"}.get(train.get("algorithm", "dqn"), "")


def learner_rows(root: Path, m: str, sec: Any, refs: dict[str, float | None]) -> list[dict[str, Any]]:
    """Per configuration, a row for its ``best/`` learners and one for its final learners on map ``m``."""
    rows = []
    for config in sec.configs:
        trained = [s for s in sec.train_seeds if _json(root / train_key(m, config, s) / "run.json").get("status") == "finished"]
        walls = [episodes_wall_s(root, m, config, s) for s in trained]
        statistic, at, averaged = validation_curve(root, m, config, tuple(trained))
        for test in TESTS:
            per_seed: list[float] = []
            summaries: list[dict[str, Any]] = []
            for k in sec.test_seeds:
                found = load_summaries(root / test_key(m, config, s, test, k) for s in trained)
                if found:
                    per_seed.append(float(np.mean([float(s["trip_delay_s"]) for s in found])))
                    summaries += found
            if not summaries:
                continue
            saved = [_json(root / test_key(m, config, s, test, k) / "config.json") for s in trained for k in sec.test_seeds]
            saved = [c for c in saved if c]
            name = learner_label(saved[0].get("train", {})) if saved else ""
            row = {"map": m, "controller": f"{config} ({test.removeprefix('test-')})", "kind": "learner", "resco": name, "published_s": refs.get(name) if name else None}
            row["trained_episodes"] = _shown_range([c.get("trained_episodes") for c in saved])
            row.update(resco_statistic_s=statistic, statistic_after_episodes=at, train_seeds=averaged)
            known = [w for w in walls if w is not None]
            row["train_wall_min"] = float(np.mean(known)) / 60 if known else float("nan")
            rows.append(_stats(row, per_seed, summaries))
    return rows


def _shown_range(values: list[Any]) -> str:
    got = sorted({int(v) for v in values if v is not None})
    return "" if not got else str(got[0]) if len(got) == 1 else f"{got[0]}-{got[-1]}"


def _pct(ours: float, theirs: float) -> float:
    return (ours - theirs) / theirs * 100.0


def _versus(ours: float, name: str, theirs: float | None, slack: float = 0.0) -> str:
    """Ours against a published delay; the target is met at most ``slack`` (a fraction) above it."""
    if theirs is None:
        return f"vs RESCO {name}: not published"
    pct = _pct(ours, theirs)
    goal = "at or below" if slack == 0 else f"within {slack * 100:g} %"
    verdict = f"{goal}: met" if pct <= slack * 100 else f"{goal}: missed"
    return f"vs RESCO {name} {theirs:g} s: {pct:+.1f} % ({verdict})"


def headline(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The learner row the targets judge: the ``best/`` learners of the first configuration with
    test runs (rows come in the order of the configurations, the search's choice first). It is
    fixed before any test is read: never the lowest of several test rows."""
    return next((r for r in rows if r["kind"] == "learner" and r["controller"].endswith("(best)") and math.isfinite(r["trip_delay_s"])), None)


def targets(rows: list[dict[str, Any]], refs: dict[str, float | None]) -> str:
    """The map's targets in one line: does the headline learner reach RESCO's best published learner
    and beat our best rule-based controller; how our lane Max Pressure compares with RESCO's MP and Greedy."""
    rules = [r for r in rows if r["kind"] == "controller" and math.isfinite(r["trip_delay_s"])]
    parts = []
    best = headline(rows)
    if best is not None:
        said = f"learner {best['controller']} {best['trip_delay_s']:.1f} s"
        theirs = [(refs[n], n) for n in LEARNERS if refs.get(n) is not None]
        if theirs:
            value, name = min(theirs)
            reached = "reached" if best["trip_delay_s"] <= value else "NOT reached"
            said += f": RESCO's best learner ({name} {value:g} s) {reached} ({_pct(best['trip_delay_s'], value):+.1f} %)"
        if rules:
            rule = min(rules, key=lambda r: r["trip_delay_s"])
            beaten = "beaten" if best["trip_delay_s"] < rule["trip_delay_s"] else "NOT beaten"
            said += f"; our best rule-based controller ({rule['controller']} {rule['trip_delay_s']:.1f} s) {beaten}"
        parts.append(said)
    elif rules:
        rule = min(rules, key=lambda r: r["trip_delay_s"])
        parts.append(f"no learner finished yet; our best rule-based controller {rule['controller']} {rule['trip_delay_s']:.1f} s")
    lane = next((r for r in rules if r["controller"] == "max-pressure-lane"), None)
    if lane is not None and refs:
        mine = lane["trip_delay_s"]
        parts.append(f"max-pressure-lane {mine:.1f} s {_versus(mine, 'MaxPressure', refs.get('MaxPressure'))}, {_versus(mine, 'Greedy', refs.get('Greedy'), WITHIN)}")
    return "; ".join(parts) if parts else "no finished runs to compare"


COLUMNS = [
    ("controller", "controller"), ("resco", "RESCO's"), ("runs", "test runs"), ("trip_delay_s", "trip delay (s)"), ("trip_delay_ci95", "± 95 %"),
    ("throughput_veh_h", "throughput (veh/h)"), ("trips_waiting_to_enter", "waiting to enter"), ("published_s", "RESCO published (s)"),
    ("resco_statistic_s", "RESCO's statistic (s)"), ("statistic_after_episodes", "after episodes"), ("trained_episodes", "learners after episodes"),
    ("train_wall_min", "training wall (min)"),
]  # fmt: skip
LEARNER_ONLY = ("resco_statistic_s", "statistic_after_episodes", "trained_episodes", "train_wall_min")


def _display(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` as the Markdown shows it: ``-`` where a number does not apply or is not published."""
    blank = [k for k in LEARNER_ONLY if row["kind"] == "controller"] + [k for k in ("published_s", "resco") if not row.get(k)]
    published = {"published_s": f"{row['published_s']:g}"} if row.get("published_s") else {}  # as the source writes it
    return {**row, **published, **{k: "-" for k in blank}}


def map_section(root: Path, m: str, sec: Any, rows: list[dict[str, Any]], refs: dict[str, float | None], search_maps: tuple[str, ...] = ()) -> list[str]:
    """The Markdown of one map: what its runs simulated, the table, RESCO's numbers and the targets
    (``search_maps``: the maps the learner configuration was chosen on)."""
    folders = [controller_key(m, c, k) for c in sec.controllers for k in sec.test_seeds]
    folders += [test_key(m, c, s, t, k) for c in sec.configs for s in sec.train_seeds for t in TESTS for k in sec.test_seeds]
    env = next((c["env"] for c in map(_json, (root / f / "config.json" for f in folders)) if "env" in c), None)
    lines = [f"## {m}", ""]
    if m in search_maps:
        lines.append("A search map: the learner configuration was chosen on its validation episodes (`reproduce resco-search`), so its learner rows are no independent test.")
    if env:
        timing = env.get("timing", {})
        lines.append(
            f"Episodes of {env['episode_s']:g} s, control step {timing['control_step_s']:g} s, yellow {timing['yellow_s']:g} s, "
            f"maximum green {timing['max_green_s']:g} s (the runs' config.json)."
        )
    finished = [(c, s) for c in sec.configs for s in sec.train_seeds if _json(root / train_key(m, c, s) / "run.json").get("status") == "finished"]
    walls = [w for w in (episodes_wall_s(root, m, c, s) for c, s in finished) if w is not None]
    if walls:
        lines.append(
            f"Training wall time on this map: {sum(walls) / 60:.1f} min for {len(walls)} training(s) (the episodes' wall_s in episodes.csv: "
            "simulation and learning over every part of a resumed training, validation and checkpoints excluded)."
        )
    dropping = sum(r["dropped"] > 0 for r in rows)
    lines.append("No vehicle dropped in any run, so the trip delay is RESCO's." if not dropping else f"WARNING: {dropping} row(s) dropped vehicles: their trip delay is not RESCO's.")
    unpublished = "not published as numbers (RESCO's repository shows this map's results only in a figure)"
    shown = ", ".join(f"{k} {'-' if v is None else f'{v:g}'}" for k, v in refs.items()) if refs else unpublished
    lines += ["", markdown_table([_display(r) for r in rows], COLUMNS), f"RESCO published (trip delay, s): {shown}.", "", f"**Targets**: {targets(rows, refs)}.", ""]
    return lines


def overview(by_map: dict[str, list[dict[str, Any]]], refs: dict[str, dict[str, float | None]], configs: tuple[str, ...], chosen: str | None = None) -> list[str]:
    """The learner targets over all maps, one line per configuration (its ``best/`` learners): on
    how many maps they reach RESCO's best published learner and beat our best rule-based controller."""
    lines = ["**Overview** (per configuration, its `best/` learners, greedy, on the test seeds):", ""]
    for config in configs:
        reached, published_maps, beaten, trained = 0, 0, 0, 0
        for m, rows in by_map.items():
            row = next((r for r in rows if r["kind"] == "learner" and r["controller"] == f"{config} (best)" and math.isfinite(r["trip_delay_s"])), None)
            if row is None:
                continue
            trained += 1
            rules = [r["trip_delay_s"] for r in rows if r["kind"] == "controller" and math.isfinite(r["trip_delay_s"])]
            beaten += bool(rules) and row["trip_delay_s"] < min(rules)
            theirs = [refs.get(m, {}).get(n) for n in LEARNERS if refs.get(m, {}).get(n) is not None]
            if theirs:
                published_maps += 1
                reached += row["trip_delay_s"] <= min(theirs)
        role = " (the search's choice)" if config == chosen else ""
        said = f"- {config}{role}: tested on {trained} of {len(by_map)} maps"
        if trained:
            said += (
                f"; at or below RESCO's best published learner on {reached} of the {published_maps} of them with published numbers, "
                f"and below our best rule-based controller on {beaten} of {trained}"
            )
        lines.append(said + ".")
    return lines


def report_resco(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    """``resco/README.md`` and ``resco/summary.csv`` from the finished runs under ``root``."""
    sec = plan.resco
    if sec is None:
        return []
    refs = published()
    root = Path(root)
    chosen = chosen_candidate(root)
    if chosen in sec.configs:  # the search's choice is the headline wherever it has been tested
        sec = replace(sec, configs=(chosen, *(c for c in sec.configs if c != chosen)))
    by_map = {m: controller_rows(root, m, sec, refs.get(m, {})) + learner_rows(root, m, sec, refs.get(m, {})) for m in sec.maps}
    by_map = {m: rows for m, rows in by_map.items() if rows}
    if not by_map:
        return []
    lines = [
        "# RESCO's benchmark maps",
        "",
        f"{sec.describe(scale)}. Every map under its protocol (as `--map` runs it): its control step and yellow, a maximum green, "
        "no warm-up, no vehicle dropped, no teleport.",
        "",
        "Trip delay: per vehicle due to depart, its time loss plus its departure delay; vehicles still on the road or never "
        "inserted at the end are charged their wait until then (RESCO's definition). Mean and Student-t 95 % interval over "
        "the test seeds (a learner's value at a test seed: the mean over its training seeds); throughput and vehicles still "
        "waiting to enter at the end: means over the same runs. Learners: their `best/` learners (lowest validation trip "
        "delay) and their final ones, greedy.",
        "",
        "RESCO's statistic: the lowest point of the validation trip-delay curve averaged over training seeds (`val_trip_delay_s` "
        "of episodes.csv). This is our greedy validation curve; RESCO's is its training curve; both are optimistic, the best "
        "of many episodes measured on the episodes it is chosen on. RESCO published: its average trip delays "
        "(experiments/reference/resco_published.csv; `-`: not given); RESCO's column is our nearest counterpart.",
        "",
    ]
    lines += [*overview(by_map, refs, sec.configs, chosen), "", "Each map's targets judge one learner row: the `best/` learners of the search's choice where it has been tested there, else of the next configuration.", ""]
    for m, rows in by_map.items():
        lines += map_section(root, m, sec, rows, refs.get(m, {}), plan.resco_search.maps if plan.resco_search is not None else ())
    out = root / ROOT
    md = out / "README.md"
    atomic_write_text(md, "\n".join(lines))
    return [write_csv(out / "summary.csv", [r for rows in by_map.values() for r in rows]), md]
