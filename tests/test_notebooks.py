"""The comparison notebooks of experiments/notebooks/ run on a small crafted results tree, and the
numbers they print are the ones worked out by hand from the crafted files below."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")
pytest.importorskip("matplotlib")

from nbclient import NotebookClient  # noqa: E402
from nbclient.exceptions import CellExecutionError  # noqa: E402

NB_DIR = Path(__file__).resolve().parents[1] / "experiments" / "notebooks"
NOTEBOOKS = ("schemes_vs_max_pressure.ipynb", "reward_weights.ipynb", "max_green_sensitivity.ipynb", "sim_to_real.ipynb")
AGENTS = ("X11", "X12", "X21", "X22")
STEPS = 10  # metrics rows per run: time 305, 310, ..., 350 s

# -- the crafted results tree --------------------------------------------------------------------------

# testing: (network delay s, queue veh, fuel ml/s, throughput veh/h, trip delay s, dropped) for seed 0 and 1
TESTING = {
    "testing/controllers/max-pressure": [(100.0, 200.0, 500.0, 7000.0, 150.0, 1000), (110.0, 220.0, 520.0, 7200.0, 160.0, 1100)],
    "testing/controllers/fixed-time": [(120.0, 240.0, 480.0, 7400.0, 140.0, 900), (130.0, 260.0, 500.0, 7600.0, 150.0, 950)],
    "testing/tuned/idql": [(95.0, 190.0, 505.0, 6900.0, 155.0, 1050), (105.0, 210.0, 515.0, 7100.0, 165.0, 1150)],
    "testing/tuned/s2rl": [(90.0, 180.0, 495.0, 6800.0, 158.0, 1200), (100.0, 200.0, 505.0, 7000.0, 168.0, 1300)],
    "testing/tuned/s2r2l": [(80.0, 170.0, 490.0, 6600.0, 160.0, 1400), (90.0, 190.0, 500.0, 6800.0, 170.0, 1500)],
}
# sensitivity: max green -> network delay of seed 0 and 1 (queue = 2 x delay, fuel = 400 + delay)
SENS_S2R2L = {30: (70.0, 80.0), 40: (60.0, 70.0), 50: (55.0, 65.0), 60: (50.0, 60.0)}
SENS_MP = {30: (90.0, 100.0), 40: (100.0, 120.0), 50: (105.0, 115.0), 60: (110.0, 130.0)}
# weights: self weight folder -> first avg_delay_s value of seed 0; seed 1 starts 10 s higher; +1 s a row
WEIGHTS = {"n0": 40.0, "n2": 10.0, "n10": 25.0}


def _summary(delay, queue, fuel, throughput, trip, dropped, controller="s2r2l"):
    # intersections: X11 = delay - 10, X12 = delay, X21 = delay + 10, X22 = delay + 20 (queue likewise / 4)
    inter = {a: {"delay_s": delay + 10.0 * (k - 1), "queue_veh": queue / 4 + k - 1.5} for k, a in enumerate(AGENTS)}
    return {
        "controller": controller,
        "mean_avg_delay_s": delay,
        "mean_queue_veh": queue,
        "mean_fuel_ml_s": fuel,
        "throughput_veh_h": throughput,
        "trip_delay_s": trip,
        "dropped": dropped,
        "recorded_from_s": 305.0,
        "recorded_to_s": 350.0,
        "intersections": inter,
    }


def _metrics_csv(delays, queue0=100.0, fuel0=500.0):
    head = ["time_s", "avg_delay_s", "queue_veh", "fuel_ml_s", "in_network", "dropped"]
    head += [f"{a}_{q}" for a in AGENTS for q in ("delay_s", "queue_veh")]
    lines = [",".join(head)]
    for i, d in enumerate(delays):
        cells = [305.0 + 5 * i, d, queue0 + i, fuel0 + 2 * i, 300 + i, 10 * i]
        cells += [v for _a in AGENTS for v in (d, (queue0 + i) / 4)]
        lines.append(",".join(f"{c:g}" for c in cells))
    return "\n".join(lines) + "\n"


def _write_run(folder: Path, summary: dict, delays) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(summary, indent=1))
    (folder / "metrics.csv").write_text(_metrics_csv(delays, summary["mean_queue_veh"], summary["mean_fuel_ml_s"]))


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("results")
    for rel, seeds in TESTING.items():
        name = rel.rsplit("/", 1)[1]
        for seed, values in enumerate(seeds):
            delay = values[0]
            _write_run(root / rel / f"seed{seed}", _summary(*values, controller=name), [delay - 4.5 + i for i in range(STEPS)])
    # an unfinished S2R2L run (no summary.json yet): must be ignored
    (root / "testing/tuned/s2r2l/seed2").mkdir(parents=True)
    (root / "testing/tuned/s2r2l/seed2/metrics.csv").write_text(_metrics_csv([9999.0] * 3))

    for scheme in ("idql", "s2rl", "s2r2l"):
        for seed in (0, 1):
            d = root / "training" / "tuned" / scheme / f"seed{seed}"
            d.mkdir(parents=True)
            d.joinpath("episodes.csv").write_text(
                "episode,mean_avg_delay_s,mean_queue_veh,mean_fuel_ml_s,throughput_veh_h,dropped,epsilon\n"
                f"0,{150 + seed},300,600,6000,1500,0.5\n"
                f"1,{120 + seed},260,560,6500,1300,0.2\n"
                f"2,{100 + seed},240,540,6800,1200,0.1\n"
            )

    for folder, first in WEIGHTS.items():
        for seed in (0, 1):
            start = first + 10.0 * seed
            s = _summary(start + 4.5, 150.0, 480.0, 6500.0 + seed, 150.0, 1000 + seed)
            _write_run(root / "weights" / "tuned" / folder / f"seed{seed}" / "test", s, [start + i for i in range(STEPS)])

    for g in SENS_S2R2L:
        for seed in (0, 1):
            for base, table, name in (("sensitivity/tuned/s2r2l", SENS_S2R2L, "s2r2l"), ("sensitivity/controllers/max-pressure", SENS_MP, "max-pressure")):
                delay = table[g][seed]
                s = _summary(delay, 2 * delay, 400.0 + delay, 7000.0 - delay, delay + 50.0, int(10 * delay), controller=name)
                _write_run(root / base / f"seed{seed}" / f"max_green_{g}", s, [delay] * STEPS)
    return root


# -- running --------------------------------------------------------------------------------------------


def _execute(name: str, root: Path, monkeypatch) -> "nbformat.NotebookNode":
    monkeypatch.setenv("SB3_TSC_RESULTS", str(root))
    monkeypatch.setenv("SB3_TSC_CONFIG", "tuned")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(NB_DIR / name, as_version=4)
    NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(NB_DIR)}}).execute()
    return nb


def _text(nb) -> str:
    """Everything the notebook printed or displayed as text or Markdown."""
    parts = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream":
                parts.append(out["text"])
            for mime in ("text/plain", "text/markdown"):
                if mime in out.get("data", {}):
                    parts.append(out["data"][mime])
    return "\n".join(parts)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_is_clean_nbformat_v4(name):
    nb = nbformat.read(NB_DIR / name, as_version=4)
    nbformat.validate(nb)
    assert nb.nbformat == 4
    assert nb.cells[0].cell_type == "markdown" and "python experiments/run.py reproduce" in nb.cells[0].source
    assert "results/README.md" in nb.cells[0].source
    first_code = next(c for c in nb.cells if c.cell_type == "code")
    assert 'RESULTS = Path(os.environ.get("SB3_TSC_RESULTS", "../../results"))' in first_code.source
    assert 'CONFIG = os.environ.get("SB3_TSC_CONFIG", "tuned")' in first_code.source
    assert all(not c.get("outputs") and c.get("execution_count") is None for c in nb.cells if c.cell_type == "code")


def test_schemes_vs_max_pressure(results, monkeypatch):
    text = _text(_execute("schemes_vs_max_pressure.ipynb", results, monkeypatch))
    # network delay: MP (100 + 110) / 2 = 105, S2R2L (80 + 90) / 2 = 85 (seed2 has no summary.json);
    # (105 - 85) / 105 x 100 = 19.047619...
    assert "S2R2L vs MP, network delay: +19.05 % (MP 105.00 s, S2R2L 85.00 s)" in text
    # IDQL: (95 + 105) / 2 = 100 -> (105 - 100) / 105 = 4.76 %; network queue S2R2L 180 vs MP 210 -> 14.29 %
    assert "IDQL vs MP, network delay: +4.76 %" in text
    assert "S2R2L vs MP, network queue: +14.29 %" in text
    # summary table: S2R2L delay 85 with sample sd of (80, 90) = 7.07; 2 seeds, not 3
    assert "| tuned | S2R2L | 2 | 85.0 ± 7.1 |" in text
    # Table 4 row X22 (= network delay + 20): MP 125, S2R2L 105 -> 16.0 %
    assert "| X22 | 125.0 |" in text and "| 105.0 | 16.0 |" in text
    # S2R2L: lower delay than MP but throughput (6700 vs 7100) and dropped (1450 vs 1050) worse
    assert "S2R2L: throughput -5.6 % vs MP, dropped +400 vs MP  <- lower delay than MP" in text
    assert "S2R2L: 3 episode(s)" in text


def test_reward_weights(results, monkeypatch):
    text = _text(_execute("reward_weights.ipynb", results, monkeypatch))
    # n = 2: seed 0 delays 10..19, seed 1 20..29 -> pooled median (19 + 20) / 2 = 19.5,
    # quartiles at positions 4.75 and 14.25 of 10..29 -> 14.75 and 24.25
    assert "n = 2: median delay 19.50 s" in text
    assert "19.50 [14.75, 24.25]" in text
    assert "n = 0: median delay 49.50 s" in text and "n = 10: median delay 34.50 s" in text
    assert "lowest median delay: n = 2" in text


def test_max_green_sensitivity(results, monkeypatch):
    text = _text(_execute("max_green_sensitivity.ipynb", results, monkeypatch))
    # max green 40: MP (100 + 120) / 2 = 110, S2R2L (60 + 70) / 2 = 65 -> (110 - 65) / 110 = 40.909 %;
    # thesis Table 6: MP 148.3, S2R2L 135.9 -> 12.4 / 148.3 = 8.36 %
    assert "max green 40 s, mean_avg_delay_s: S2R2L vs MP +40.91 % (thesis +8.36 %)" in text
    # fuel = 400 + delay: MP 510, S2R2L 465 at 40 -> 8.82 %; thesis 395.5 vs 391.5 -> 1.01 %
    assert "max green 40 s, mean_fuel_ml_s: S2R2L vs MP +8.82 % (thesis +1.01 %)" in text
    assert "| 40 | 110.0 ± 14.1 | 65.0 ± 7.1 | +40.9 % | 148.3 | 135.9 | +8.4 % |" in text


def _point(delay, trip, throughput, episodes=None):
    return {"real_episodes": episodes, "mean_avg_delay_s": delay, "trip_delay_s": trip, "throughput_veh_h": throughput}


def test_sim_to_real(tmp_path, monkeypatch):
    root = tmp_path / "results"
    for seed, shift in (("seed0", 0.0), ("seed1", 20.0)):
        base = root / "sim_to_real" / seed
        curves = {
            "zero-shot": [_point(100.0 + shift, 200.0, 5000.0, 0)],
            "importance": [_point(100.0 + shift, 200.0, 5000.0, 0), _point(95.0 + shift, 198.0, 5050.0, 1), _point(90.0 + shift, 195.0, 5100.0, 2)],
        }
        for method, curve in curves.items():
            (base / "real" / method).mkdir(parents=True)
            (base / "real" / method / "curve.json").write_text(json.dumps({"curve": curve}))
        for folder, summary in ((base / "real" / "max-pressure", _point(92.0 + shift, 199.0, 5080.0)), (base / "sim" / "ppo-test", _point(70.0 + shift, 150.0, 5500.0))):
            folder.mkdir(parents=True)
            (folder / "summary.json").write_text(json.dumps(summary))
    text = _text(_execute("sim_to_real.ipynb", root, monkeypatch))
    # importance: seed 0 100 -> 90 (-10 %), seed 1 120 -> 110 (-8.33 %): mean -9.17 %; levels (90 + 110) / 2 = 100
    assert "importance after 2 real episode(s): delay 100.00 s vs its zero-shot 110.00 s (-9.17 %), Max Pressure in real 102.00 s" in text
    assert "zero-shot after 0 real episode(s): delay 110.00 s vs its zero-shot 110.00 s (+0.00 %)" in text
    # the table: importance after 1 real episode, (95 + 115) / 2 = 105, sd 14.1
    assert "| importance | 1 | 2 | 105.0 ± 14.1 |" in text
    assert "PPO (sim/ppo-test) in simulation: delay 80.00 s over 2 seed(s)" in text


@pytest.mark.parametrize("folders", [False, True], ids=["empty", "no-finished-runs"])
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_fails_loudly_without_runs(name, folders, tmp_path, monkeypatch):
    if folders:  # the experiment folders exist, but hold only an unfinished run
        for rel in ("testing/tuned/s2r2l/seed0", "weights/tuned/n2/seed0/test", "sensitivity/tuned/s2r2l/seed0/max_green_40"):
            (tmp_path / rel).mkdir(parents=True)
            (tmp_path / rel / "metrics.csv").write_text(_metrics_csv([1.0, 2.0]))
    with pytest.raises(CellExecutionError) as err:
        _execute(name, tmp_path, monkeypatch)
    assert "FileNotFoundError" in str(err.value)
    assert "python experiments/run.py reproduce" in str(err.value)
