"""The self-weight study as a comparison with Max Pressure (``weights/weights_vs_mp_<config>``).

S2R2L trained with each self weight n is tested on the test seeds of the scheme comparison, whose
Max Pressure runs (``testing/controllers/max-pressure/seedN``) face the same vehicles; so every
weight is compared with Max Pressure seed by seed, as the headline compares the learners. The
weights and the three quantities make one family of comparisons, corrected together (Holm-adjusted
p-values, Bonferroni-simultaneous intervals). With one seed only the changes are shown without
intervals or p-values.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from sb3_tsc.metrics import atomic_write_text, read_summary
from sb3_tsc.reproduce.figures import seed_dirs
from sb3_tsc.reproduce.headline import BASELINE, QUANTITIES, claims, mean_of, seed_summaries
from sb3_tsc.reproduce.paired import change_cell, family_note, held_description, paired_family, seed_label
from sb3_tsc.reproduce.specs import Scale
from sb3_tsc.reproduce.tables import markdown_table, write_csv

FAMILY = "every self weight x 3 quantities, those with at least 2 paired seeds"


def weight_folder(root: Path, config: str, n: float) -> Path:
    """The runs of S2R2L with self weight ``n`` (one ``seedN`` folder per test seed)."""
    return Path(root) / "weights" / config / f"n{n:g}"


def weight_seed_dirs(root: Path, config: str, n: float) -> list[Path]:
    """The seed folders of self weight ``n`` whose test run has finished."""
    return [d for d in seed_dirs(weight_folder(root, config, n)) if (d / "test" / "summary.json").is_file()]


def weight_rows(root: Path, config: str, self_weights: Iterable[float]) -> list[dict[str, Any]]:
    """One row per self weight with finished test runs: means over seeds and the paired changes
    against Max Pressure, corrected over the whole table.

    Parameters
    ----------
    root:
        The results root.
    config:
        The training configuration of the study.
    self_weights:
        The self weights n of the study, in order.
    """
    reference = seed_summaries(Path(root) / "testing" / "controllers" / BASELINE)
    compared = []
    for n in self_weights:
        runs = {d.name: read_summary(d / "test" / "summary.json") for d in weight_seed_dirs(root, config, n)}
        if not runs:
            continue
        row: dict[str, Any] = {"config": config, "controller": "s2r2l", "self_weight": n}
        row.update(seeds=len(runs), test_seeds=seed_label(runs))
        for key, _label in QUANTITIES:
            row[key], row[f"{key}_ci95"] = mean_of(runs, key)
        compared.append((row, runs))
    m = paired_family(compared, reference, [key for key, _label in QUANTITIES])
    for row, runs in compared:
        row["family_size"] = m
        row["baseline_seeds"] = seed_label(s for s in runs if s in reference)
    return [row for row, _runs in compared]


def report_weight_changes(root: Path, scale: Scale, config: str, self_weights: Iterable[float]) -> list[Path]:
    """``weights/weights_vs_mp_<config>.csv`` and ``.md``: every self weight against Max Pressure.

    Parameters
    ----------
    root:
        The results root.
    scale:
        The scale the runs were made at (named in the text, with the seeds the rows hold).
    config:
        The training configuration of the study.
    self_weights:
        The self weights n of the study, in order.
    """
    rows = weight_rows(Path(root), config, self_weights)
    if not rows:
        return []
    out = Path(root) / "weights"
    csv_path = write_csv(out / f"weights_vs_mp_{config}.csv", rows)
    shown = []
    for row in rows:
        cells = {"self_weight": f"{row['self_weight']:g}", "seeds": row["seeds"], "test_seeds": row["test_seeds"]}
        cells.update({key: f"{row[key]:.1f}" for key, _label in QUANTITIES})
        cells.update({f"{key}_vs_mp": change_cell(row, key) for key, _label in QUANTITIES})
        shown.append(cells)
    columns = [("self_weight", "n"), ("seeds", "seeds"), ("test_seeds", "test seeds")]
    columns += [(key, f"{label}, mean") for key, label in QUANTITIES]
    columns += [(f"{key}_vs_mp", f"{label.split(' (')[0]} vs MP %, mean [simultaneous 95 % CI]") for key, label in QUANTITIES]
    held = {d.name for n in self_weights for d in weight_seed_dirs(root, config, n)}
    lines = [
        f"# S2R2L self weight against Max Pressure, config '{config}'",
        "",
        f"{held_description(scale, held)}. {family_note(rows[0]['family_size'], FAMILY)}",
        "",
        markdown_table(shown, columns),
    ]
    lines += [f"- n = {row['self_weight']:g}: {claims({**row, 'config': '-', 'controller': 's2r2l'})}" for row in rows]
    md = out / f"weights_vs_mp_{config}.md"
    atomic_write_text(md, "\n".join(lines) + "\n")
    return [csv_path, md]
