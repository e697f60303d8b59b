"""How the benchmark maps' learner configuration is chosen: candidates compared on validation only.

``[resco-search]`` of the plan names a few benchmark maps (a subset, so the other maps stay an
honest test of the choice) and candidate training configurations (files of the configs folder:
DQN and PPO, independent and shared). Per search map, :func:`resco_search_runs` gives:

* ``resco-search/<map>/reference/<controller>/val-seed<v>``: the reference controller (default
  max-wave, the strongest rule-based controller of the maps' own table) on the validation seed
  ``v`` of the search's training seed;
* ``resco-search/<map>/<candidate>/train``: each candidate trained under the map's protocol,
  validating on that same seed.

A candidate's score on a map is the lowest point of its validation trip-delay curve (the
episode its ``best/`` learners come from) over the reference's trip delay on the same seed; its
score is their geometric mean over the search maps (so the ranking does not depend on the
references), and the lowest score is chosen. No test seed is ever
run: the search's seeds are refused when they are test seeds of ``[resco]``. The choice and its
table land in ``resco-search/summary.md`` and ``resco-search/chosen.json``; to train the chosen
configuration on every map, name it in ``[resco] configs``.
"""

from __future__ import annotations

import json

import math
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.metrics import atomic_write_text, read_summary, write_json
from sb3_tsc.reproduce.plan import Plan
from sb3_tsc.reproduce.resco_plan import HOUR, RescoSearchPlan
from sb3_tsc.reproduce.specs import RunSpec, Scale
from sb3_tsc.reproduce.tables import markdown_table, read_episodes_csv, write_csv

ROOT = "resco-search"


def reference_key(map_name: str, controller: str, seed: int) -> str:
    return f"{ROOT}/{map_name}/reference/{controller}/val-seed{seed}"


def candidate_key(map_name: str, candidate: str) -> str:
    return f"{ROOT}/{map_name}/{candidate}/train"


def resco_search_runs(scale: Scale, sec: RescoSearchPlan, test_seeds: tuple[int, ...]) -> list[RunSpec]:
    """Every run of the search at ``scale`` (see the module's description); ``test_seeds`` are never used."""
    sec.check_apart_from(test_seeds)
    seconds = sec.episode_s_at(scale)
    every = sec.validation_every_at(scale)
    overrides = {} if every is None else {"overrides": {"validation_every": every}}
    runs = []
    for m in sec.maps:
        runs.append(RunSpec(reference_key(m, sec.reference, sec.validation_seed), "controller", {"controller": sec.reference, "seconds": seconds, "seed": sec.validation_seed, "map": m}))
        for c in sec.candidates:
            params = {"config": c, "seed": sec.train_seed, "episodes": sec.train_episodes_at(scale), "episode_s": seconds, "map": m, **overrides}
            runs.append(RunSpec(candidate_key(m, c), "train", params))
    return runs


def candidate_scores(root: Path, sec: RescoSearchPlan) -> list[dict[str, Any]]:
    """Per candidate: per map its best and last validation trip delay and their ratios to the
    reference, and its score (NaN until every map's training has validated)."""
    rows = []
    for c in sec.candidates:
        row: dict[str, Any] = {"candidate": c}
        ratios = []
        for m in sec.maps:
            ref_file = Path(root) / reference_key(m, sec.reference, sec.validation_seed) / "summary.json"
            ref = float(read_summary(ref_file)["trip_delay_s"]) if ref_file.is_file() else math.nan
            episodes = Path(root) / candidate_key(m, c) / "episodes.csv"
            curve = read_episodes_csv(episodes) if episodes.is_file() else {}
            values = [float(v) for v in curve.get("val_trip_delay_s", []) if math.isfinite(v)]
            best = min(values) if values else math.nan
            row.update({f"{m}_best_s": best, f"{m}_last_s": values[-1] if values else math.nan, f"{m}_reference_s": ref})
            row[f"{m}_ratio"] = best / ref if values and math.isfinite(ref) and ref > 0 else math.nan
            ratios.append(row[f"{m}_ratio"])
        # geometric mean: the ranking does not depend on the references (a reference that jams
        # on the validation seed would otherwise weigh its map down to nothing)
        row["score"] = float(np.exp(np.mean(np.log(ratios)))) if all(math.isfinite(r) and r > 0 for r in ratios) else math.nan
        rows.append(row)
    return rows


def chosen_candidate(root: Path) -> str | None:
    """The configuration the search chose (``<root>/resco-search/chosen.json``); None before it has
    chosen, or when the file cannot be read."""
    try:
        name = json.loads((Path(root) / ROOT / "chosen.json").read_text())["candidate"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return name if isinstance(name, str) else None


def report_resco_search(root: Path, scale: Scale, plan: Plan) -> list[Path]:
    """``resco-search/summary.md``, ``candidates.csv`` and (once every candidate is scored) ``chosen.json``."""
    sec: RescoSearchPlan | None = plan.resco_search
    if sec is None:
        return []
    rows = candidate_scores(Path(root), sec)
    if not any(math.isfinite(r[f"{m}_best_s"]) for r in rows for m in sec.maps):
        return []
    out = Path(root) / ROOT
    written = [write_csv(out / "candidates.csv", rows)]
    scored = [r for r in rows if math.isfinite(r["score"])]
    complete = len(scored) == len(rows)
    columns = [("candidate", "candidate")]
    for m in sec.maps:
        columns += [(f"{m}_best_s", f"{m}: best validation (s)"), (f"{m}_last_s", f"{m}: last (s)"), (f"{m}_ratio", f"{m}: best / {sec.reference}")]
    columns.append(("score", "score"))
    ref = ", ".join(f"{m} {r:.1f} s" for m in sec.maps if math.isfinite(r := rows[0][f"{m}_reference_s"]))
    text = [
        "# The benchmark maps' learner configuration, chosen on validation only",
        "",
        f"Search maps {', '.join(sec.maps)} (the other maps of `reproduce resco` never took part in the choice). Every candidate trained "
        f"{sec.train_episodes_at(scale)} episodes of {_length(sec.episode_s_at(scale))} per map with training seed {sec.train_seed}, under the map's "
        f"protocol, and validated greedily on SUMO seed {sec.validation_seed} (never a test seed). A candidate's score on a map: its lowest "
        f"validation trip delay (where its best/ learners come from) over {sec.reference}'s on the same seed ({ref or 'not run yet'}); its score: "
        "the geometric mean over the maps (the ranking does not depend on the references); lower is better, 1.0 is the reference. One training seed per candidate: a ranking with little margin is not "
        "a difference.",
        "",
        markdown_table(rows, columns, digits=3),
        "",
    ]
    if complete:
        best = min(scored, key=lambda r: r["score"])  # ties: the first candidate of the plan
        write_json(out / "chosen.json", {"candidate": best["candidate"], "score": best["score"], "maps": list(sec.maps), "train_seed": sec.train_seed, "validation_seed": sec.validation_seed})
        written.append(out / "chosen.json")
        text.append(f"Chosen: `{best['candidate']}` (score {best['score']:.3f}); to train it on every map, name it in `[resco] configs`.")
    else:
        text.append(f"Not chosen yet: {len(rows) - len(scored)} candidate(s) lack a validation on every search map.")
    atomic_write_text(out / "summary.md", "\n".join(text) + "\n")
    return [*written, out / "summary.md"]


def _length(seconds: float | str) -> str:
    return "the map's hour" if seconds == HOUR else f"{float(seconds):g} s"
