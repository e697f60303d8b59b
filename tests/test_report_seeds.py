"""A report names the seeds its runs hold: a section run on the first seed only names that seed,
never the scale's whole list."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from sb3_tsc.reproduce import load_plan, scale_from_plan
from sb3_tsc.reproduce.report_testing import report_testing

PLAN = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "reproduce.toml"


def _run(folder: Path, delay: float) -> None:
    folder.mkdir(parents=True)
    summary = {
        "mean_avg_delay_s": delay, "mean_queue_veh": 10.0, "mean_fuel_ml_s": 5.0, "throughput_veh_h": 1000.0, "trip_delay_s": 2 * delay,
        "dropped": 3, "backlog_end": 1, "intersections": {"X11": {"delay_s": delay, "queue_veh": 2.0}},
    }  # fmt: skip
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / "metrics.csv").write_text("time_s,avg_delay_s,queue_veh,fuel_ml_s\n5,1.0,2.0,3.0\n10,2.0,3.0,4.0\n")


def test_the_paper_scale_headline_on_its_first_seed_names_that_seed(tmp_path):
    plan = load_plan(PLAN)
    plan = replace(plan, fullscale=replace(plan.fullscale, seeds="first"))  # the section on one seed
    scale = scale_from_plan(plan, "paper")
    assert len(scale.seeds) > 1
    test_seed = plan.fullscale.test_seeds_of(scale)[0]
    for controller, delay in (("max-pressure", 100.0), ("fixed-time", 110.0)):
        _run(tmp_path / "testing" / "controllers" / controller / f"seed{test_seed}", delay)
    for scheme in plan.fullscale.schemes:
        _run(tmp_path / "testing" / "tuned" / scheme / f"seed{test_seed}", 90.0)
    written = report_testing(tmp_path, scale, plan, section="fullscale")
    texts = {p.name: p.read_text() for p in written if p.suffix == ".md"}
    assert set(texts) == {"table4_delay_tuned.md", "table5_queue_tuned.md", "summary.md", "headline.md"}
    listed = ", ".join(str(s) for s in scale.seeds)
    others = [str(s) for s in scale.test_seeds if s != test_seed]
    for name, text in texts.items():
        assert f"test seed {test_seed} (paired with training seed {scale.seeds[0]})" in text, name
        assert f"[{listed}]" not in text and not any(s in text for s in others), name
    assert f"| tuned | s2r2l | 1 | {test_seed} |" in texts["headline.md"] and f"| tuned | s2r2l | 1 | {test_seed} |" in texts["summary.md"]
