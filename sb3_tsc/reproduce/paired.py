"""Changes against a baseline paired by test seed, for the comparison tables: every controller of
a row faces the same vehicles as the baseline on a seed, so the per-seed change in percent is
the unit; its mean is tested against 0 with a Student-t test, and a table's comparisons are
corrected together (Holm-adjusted p-values, Bonferroni-simultaneous intervals), so that no
single comparison is read as if it were the only one made.

Also how a report names the seeds it holds (the folder names ``seedN``), which may be fewer than
the scale's list when a section runs its first seed only.
"""

from __future__ import annotations

import math
import re
from typing import Any, Iterable

import numpy as np

from sb3_tsc.reproduce.specs import Scale

LEVEL = 0.05
"""Level of every test and interval (95 % intervals)."""

CHANGE_FIELDS = ("n", "pct", "low", "high", "p", "p_holm", "sim_low", "sim_high")
"""What :func:`paired_family` gives every comparison: paired seeds, mean % change, uncorrected
interval, raw and Holm-adjusted p-value, Bonferroni-simultaneous interval."""


Runs = dict[str, dict[str, Any]]
"""Seed folder name -> summary of one controller's runs."""


def seed_label(names: Iterable[str]) -> str:
    """The seeds of ``seedN`` folder names in words: runs of three or more consecutive seeds as
    ``7101-7105``, the rest listed (``7101, 7103``); ``none`` for no folder.

    Parameters
    ----------
    names:
        Folder names (``seed7101``) or bare seeds.
    """
    text = [re.sub(r"^seed", "", str(n)) for n in names]
    if not all(t.isdigit() for t in text):
        return ", ".join(sorted(text)) or "none"
    seeds = sorted({int(t) for t in text})
    parts, start = [], 0
    for i in range(1, len(seeds) + 1):
        if i == len(seeds) or seeds[i] != seeds[i - 1] + 1:
            run = seeds[start:i]
            parts += [f"{run[0]}-{run[-1]}"] if len(run) >= 3 else [str(s) for s in run]
            start = i
    return ", ".join(parts) or "none"


def held_description(scale: Scale, held: Iterable[str], training: bool = True, tested: bool = True) -> str:
    """The scale in words, naming the seeds the report holds instead of the scale's whole lists
    (a section may run the scale's first seed only), and the training seeds paired with them.

    Parameters
    ----------
    scale:
        The scale the runs were made at.
    held:
        Seed folder names of the runs the report is made from.
    training:
        Whether to name the training episodes (as :meth:`Scale.describe`).
    tested:
        Whether ``held`` are test seeds (``False``: training seeds, for the training curves).
    """
    text = re.sub(r",? *\b(?:\w+ )?seeds \[[^\]]*\]", "", scale.describe(training=training))
    names = sorted(set(map(str, held)))
    if not tested:
        return f"{text}, {_seeds('training', names)}"
    trained_on = dict(zip(scale.test_seeds, scale.seeds))  # the k-th test seed tests the k-th training seed
    numbers = {int(n) for n in (re.sub(r"^seed", "", name) for name in names) if n.isdigit()}
    behind = [str(trained_on[s]) for s in sorted(numbers) if s in trained_on]
    return f"{text}, {_seeds('test', names)}" + (f" (paired with {_seeds('training', behind)})" if behind else "")


def _seeds(kind: str, names: list[str]) -> str:
    """``test seed 7201`` or ``test seeds 7201-7203``."""
    return f"{kind} seed{'s' if len(names) != 1 else ''} {seed_label(names)}"


def values_of(runs: Runs, key: str) -> dict[str, float]:
    """Seed folder name -> the summaries' ``key`` (NaN where a summary lacks it)."""
    return {s: float(r.get(key, math.nan)) for s, r in runs.items()}


def paired_changes(values: dict[str, float], baseline: dict[str, float]) -> dict[str, float]:
    """Seed -> change ``100 (x - b) / b`` in percent, over the seeds both hold with finite values
    and ``b != 0``.

    Parameters
    ----------
    values, baseline:
        Seed folder name -> value, of the compared controller and of the baseline.
    """
    both = [s for s in sorted(values) if s in baseline and math.isfinite(values[s]) and math.isfinite(baseline[s]) and baseline[s] != 0]
    return {s: 100.0 * (values[s] - baseline[s]) / baseline[s] for s in both}


def t_test(changes: Iterable[float]) -> dict[str, float]:
    """Mean of ``changes``, its uncorrected Student-t 95 % interval and the two-sided one-sample
    t-test of mean 0 (``n, pct, low, high, p, se``; interval and p NaN below 2 values).

    Parameters
    ----------
    changes:
        Per-seed changes in percent.
    """
    from scipy import stats

    vals = np.array([v for v in changes if math.isfinite(v)], dtype=float)
    nan = float("nan")
    out = {"n": float(vals.size), "pct": float(vals.mean()) if vals.size else nan, "low": nan, "high": nan, "p": nan, "se": nan}
    if vals.size < 2:
        return out
    se = float(vals.std(ddof=1) / math.sqrt(vals.size))
    half = float(stats.t.ppf(1 - LEVEL / 2, vals.size - 1)) * se
    # equal changes on every seed: no spread, so the test is decided by the mean alone
    t = out["pct"] / se if se > 0 else (math.copysign(math.inf, out["pct"]) if out["pct"] else 0.0)
    p = float(2 * stats.t.sf(abs(t), vals.size - 1))
    return {**out, "low": out["pct"] - half, "high": out["pct"] + half, "p": p, "se": se}


def holm(p_values: list[float]) -> list[float]:
    """Holm's step-down adjusted p-values, in the order given; NaN (no test) stays NaN and is not
    counted in the family.

    Parameters
    ----------
    p_values:
        Raw p-values of the family.
    """
    tested = sorted((p, i) for i, p in enumerate(p_values) if math.isfinite(p))
    out = [float("nan")] * len(p_values)
    running = 0.0
    for rank, (p, i) in enumerate(tested):
        running = max(running, min(1.0, (len(tested) - rank) * p))  # adjusted p-values never decrease
        out[i] = running
    return out


def correct_family(tests: list[dict[str, float]]) -> int:
    """Add to every test of :func:`t_test` its Holm-adjusted p (``p_holm``) and its Bonferroni-
    simultaneous 95 % interval (``sim_low``, ``sim_high``: t quantile at 1 - 0.05 / (2 m)); return
    the family size m (the tests with a p-value).

    Parameters
    ----------
    tests:
        Every comparison of the family, changed in place.
    """
    from scipy import stats

    adjusted = holm([t["p"] for t in tests])
    m = sum(math.isfinite(p) for p in adjusted)
    for t, p in zip(tests, adjusted):
        t["p_holm"], t["sim_low"], t["sim_high"] = p, float("nan"), float("nan")
        if math.isfinite(p):
            half = float(stats.t.ppf(1 - LEVEL / (2 * m), t["n"] - 1)) * t["se"]
            t["sim_low"], t["sim_high"] = t["pct"] - half, t["pct"] + half
    return m


def paired_family(groups: list[tuple[dict[str, Any], Runs]], reference: Runs, keys: Iterable[str], prefix: str = "vs_mp") -> int:
    """Compare every group with ``reference`` seed by seed on every quantity of ``keys``, as one
    family; write ``{key}_{prefix}_{field}`` (fields :data:`CHANGE_FIELDS`) and the per-seed
    changes ``{key}_{prefix}_per_seed`` into each group's row; return the family size.

    Parameters
    ----------
    groups:
        (row, seed folder name -> summary) of every compared controller.
    reference:
        Seed folder name -> summary of the baseline.
    keys:
        Summary keys of the quantities compared.
    """
    keys = list(keys)
    tests = []
    for row, runs in groups:
        for key in keys:
            changes = paired_changes(values_of(runs, key), values_of(reference, key))
            row[f"{key}_{prefix}_per_seed"] = "; ".join(f"{seed_label([s])}: {c:+.2f}" for s, c in changes.items())
            tests.append((row, key, t_test(changes.values())))
    m = correct_family([t for _r, _k, t in tests])
    for row, key, test in tests:
        row.update({f"{key}_{prefix}_{f}": test[f] for f in CHANGE_FIELDS})
        row[f"{key}_{prefix}_n"] = int(test["n"])
    return m


def change_cell(row: dict[str, Any], key: str, prefix: str = "vs_mp") -> str:
    """``mean [simultaneous interval]`` of a comparison, ``*`` where the Holm-adjusted p < 0.05."""
    mean, lo, hi, p = (row.get(f"{key}_{prefix}_{f}", math.nan) for f in ("pct", "sim_low", "sim_high", "p_holm"))
    if not math.isfinite(mean):
        return "n/a"
    interval = f"[{lo:+.1f}, {hi:+.1f}]" if math.isfinite(lo) else "[n/a]"
    return f"{mean:+.1f} {interval}" + ("*" if math.isfinite(p) and p < LEVEL else "")


def family_note(m: int, family: str, baseline: str = "Max Pressure") -> str:
    """How the changes of a table are tested and corrected, in words.

    Parameters
    ----------
    m:
        The family size (:func:`paired_family`).
    family:
        What the family is made of, e.g. ``every weight x 3 quantities``.
    baseline:
        The controller compared against.
    """
    if m == 0:
        return (
            f"Changes against {baseline} are paired by test seed; with fewer than 2 paired seeds per row there are no "
            "intervals or p-values (n/a)."
        )
    return (
        f"Changes against {baseline} are paired by test seed (the same vehicles): the mean per-seed change in percent and, in "
        f"brackets, its Bonferroni-simultaneous 95 % interval over the family of m = {m} comparisons ({family}; t quantile at "
        f"1 - 0.05 / (2 x {m})); * marks a Holm-adjusted p < 0.05 over the same family (two-sided paired t-test of the per-seed "
        "changes, mean 0). Holm's test is the more powerful, so a starred change may have a simultaneous interval that holds 0; "
        "the sentences below the table go by the intervals only. The CSV also holds the uncorrected 95 % intervals, the raw and "
        "adjusted p-values and the per-seed changes."
    )
