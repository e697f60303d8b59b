"""experiments/bench.py's options: every number is checked when parsed, in one line (exit code 2),
before any measurement runs."""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "experiments" / "bench.py"


def load_bench():
    spec = importlib.util.spec_from_file_location("bench_under_test", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def parser() -> argparse.ArgumentParser:
    return load_bench().make_parser()


def parse_failure(parser: argparse.ArgumentParser, argv: list[str]) -> tuple[int, str]:
    """Exit code and stderr of a parse that must fail."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), pytest.raises(SystemExit) as exc:
        parser.parse_args(argv)
    return exc.value.code, err.getvalue()


# the thesis configuration warms up 300 s before one 5 s control step; the memory section samples
# every 1000 simulated s and needs two samples
BAD = [
    (["--seconds", "nan"], "argument --seconds: nan is not a finite number"),
    (["--seconds", "-1"], "argument --seconds: -1 is not positive"),
    (["--seconds", "0"], "argument --seconds: 0 is not positive"),
    (["--seconds", "304"], "304 s is too short (a 300 s warm-up and one 5 s control step); give at least 305 s"),
    (["--seconds", "soon"], "'soon' is not a number"),
    (["--scaling", "0"], "argument --scaling: 0 is below 1; give a grid side from 1 to 30"),
    (["--scaling", "2", "31"], "argument --scaling: 31 is above 30"),
    (["--scaling", "2.5"], "'2.5' is not a whole number"),
    (["--sweep-runs", "-1"], "argument --sweep-runs: -1 is below 1; give 1 or more runs"),
    (["--sweep-runs", "0"], "argument --sweep-runs: 0 is below 1"),
    (["--memory-seconds", "inf"], "argument --memory-seconds: inf is not a finite number"),
    (["--memory-seconds", "1999"], "give at least 2000 s"),
    (["--train-episodes", "0"], "argument --train-episodes: 0 is below 2; give an even number of episodes"),
    (["--train-episodes", "3"], "argument --train-episodes: 3 is not a multiple of 2; give an even number of episodes"),
    (["--train-seconds=-inf"], "argument --train-seconds: -inf is not a finite number"),  # "-inf" alone reads as an option
    (["--train-seconds", "1e999"], "argument --train-seconds: 1e999 is not a finite number"),
    (["--sweep-seconds", "nan"], "argument --sweep-seconds: nan is not a finite number"),
    (["--sweep-seconds", "100"], "give at least 305 s"),
    (["--scaling-seconds", "0"], "argument --scaling-seconds: 0 is not positive"),
    (["--seed", "-1"], "argument --seed: -1 is below 0"),
    (["--seed", str(2**32)], f"argument --seed: {2**32} is above {2**32 - 1}"),
    (["--seed", "1.5"], "argument --seed: '1.5' is not a whole number"),
    (["--skip", "everything"], "invalid choice: 'everything'"),
    (["--training-episodes", "0"], "argument --training-episodes: 0 is below 1; give 1 to 50 episodes"),
    (["--training-episodes", "51"], "argument --training-episodes: 51 is above 50"),
    (["--training-seconds", "nan"], "argument --training-seconds: nan is not a finite number"),
    (["--training-maps", "paris"], "argument --training-maps: invalid choice: 'paris'"),
]


@pytest.mark.parametrize("argv,message", BAD)
def test_a_bad_number_fails_when_parsed_in_one_line(parser, argv, message):
    code, stderr = parse_failure(parser, argv)
    lines = stderr.strip().splitlines()
    assert code == 2 and len(lines) == 1, stderr
    assert lines[0].startswith("bench.py: error: ") and message in lines[0], stderr


def test_every_numeric_option_refuses_nan_inf_and_negatives(parser):
    """No numeric option is left unchecked: each refuses NaN, infinity and -1."""
    numeric = [a for a in parser._actions if a.option_strings and isinstance(a.default, (int, float, list)) and not isinstance(a.default, bool) and a.choices is None]
    names = {a.option_strings[0] for a in numeric}
    assert names == {"--seconds", "--seed", "--scaling", "--scaling-seconds", "--memory-seconds", "--sweep-runs", "--sweep-seconds", "--train-episodes", "--train-seconds", "--training-seconds", "--training-episodes", "--zones-seconds", "--race-seconds", "--race-episodes", "--race-every", "--peer-pairs"}
    for action in numeric:
        for text in ("nan", "inf", "-1"):
            code, stderr = parse_failure(parser, [action.option_strings[0], text])
            assert code == 2 and len(stderr.strip().splitlines()) == 1, (action.option_strings[0], text, stderr)


def test_the_defaults_and_the_shortest_values_parse(parser):
    args = parser.parse_args([])
    assert (args.seconds, args.seed, args.scaling, args.scaling_seconds, args.memory_seconds) == (3600.0, 0, [2, 4, 8, 12], 1500.0, 20000.0)
    assert (args.sweep_runs, args.sweep_seconds, args.train_episodes, args.train_seconds) == (4, 1800.0, 2, 1800.0)
    shortest = parser.parse_args(
        ["--seconds", "305", "--scaling", "1", "30", "--scaling-seconds", "305", "--memory-seconds", "2000", "--sweep-runs", "1",
         "--sweep-seconds", "305", "--train-episodes", "2", "--train-seconds", "305", "--seed", str(2**32 - 1)]
    )  # fmt: skip
    assert shortest.scaling == [1, 30] and shortest.memory_seconds == 2000.0 and shortest.seed == 2**32 - 1
    assert parser.parse_args(["--scaling"]).scaling == []  # no sizes: the section is left out
    assert (args.training_seconds, args.training_episodes, len(args.training_maps)) == (20000.0, 2, 8)
    assert parser.parse_args(["--training-maps"]).training_maps == []  # the thesis grid only


@pytest.mark.parametrize(
    "argv,message",
    [
        (["--seconds", "nan"], "--seconds: nan is not a finite number"),
        (["--train-episodes", "0"], "--train-episodes: 0 is below 2"),
        (["--scaling", "0"], "--scaling: 0 is below 1"),
        (["--networks", "thesis", "cologne8"], "--networks cologne8: the RESCO maps are run beside the peer"),
        (["--networks", "manhattan"], "argument --networks: invalid choice: 'manhattan'"),
    ],
)
def test_the_script_stops_before_any_work(argv, message):
    proc = subprocess.run([sys.executable, str(BENCH), *argv], capture_output=True, text=True, timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""  # not even the header: nothing was measured


def test_a_missing_peer_is_one_line_before_any_work():
    if importlib.util.find_spec("sumo_rl") is not None:
        pytest.skip("the peer is installed here")
    proc = subprocess.run([sys.executable, str(BENCH), "--peer", "sumo-rl"], capture_output=True, text=True, timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "--peer sumo-rl needs the peer installed" in lines[0], proc.stderr
    assert proc.stdout == ""


def fake_valgrind(folder: Path, refs_by_seconds: dict[str, str], exit_code: int = 0, refs_by_pattern: dict[str, str] | None = None) -> Path:
    """A ``valgrind`` that prints cachegrind's summary line, its count chosen by the episode length
    the counted child was given, or by a shell pattern of its arguments (the child itself is not run)."""
    script = folder / "valgrind"
    patterns = {**{f'*", {s}, "*': n for s, n in refs_by_seconds.items()}, **(refs_by_pattern or {})}
    cases = "\n".join(f'  {pattern}) n="{n}";;' for pattern, n in patterns.items())
    script.write_text(f'#!/bin/sh\ncase "$*" in\n{cases}\n  *) n="?";;\nesac\necho "==1== I   refs:      $n" >&2\nexit {exit_code}\n')
    script.chmod(0o755)
    return folder


def test_a_missing_valgrind_is_one_line_before_any_work(tmp_path):
    env = {"PATH": str(tmp_path), "HOME": str(tmp_path)}  # no valgrind on this PATH
    proc = subprocess.run([sys.executable, str(BENCH), "--instructions", "--skip", "modes"], capture_output=True, text=True, timeout=120, env=env)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "--instructions needs valgrind on the PATH" in lines[0], proc.stderr
    assert proc.stdout == ""


def test_an_episode_count_is_the_whole_run_less_the_one_step_run(tmp_path, monkeypatch):
    from sb3_tsc.benchmark import instructions

    monkeypatch.setenv("PATH", f"{fake_valgrind(tmp_path, {'3600.0': '12,345,678,901', '5.0': '2,000,000,000'})}:{Path(sys.executable).parent}")
    network = {"net": "n.net.xml", "routes": "r.rou.xml", "sumo_args": []}
    assert instructions.count_process("random", network, 3600.0, 0, str(tmp_path)) == 12_345_678_901
    assert instructions.count_episode("random", network, 3600.0, 0, str(tmp_path)) == 10_345_678_901
    monkeypatch.setenv("PATH", f"{fake_valgrind(tmp_path, {'3600.0': '1', '5.0': '1'}, exit_code=1)}:{Path(sys.executable).parent}")
    with pytest.raises(RuntimeError, match=r"the counted run of random failed \(exit 1\)"):
        instructions.count_process("random", network, 3600.0, 0, str(tmp_path))


def test_the_read_floor_count_is_the_whole_replay_less_its_first_step(tmp_path, monkeypatch):
    import pickle

    from sb3_tsc.benchmark import instructions, timing

    # the env's recorded run: signal changes and steps (its recording is not counted)
    ops = [("setProgram", "A", "stages"), ("step", 5.0), ("setPhase", "A", 1), ("step", 10.0), ("step", 15.0)]
    monkeypatch.setattr(timing, "in_child", lambda fn, mode, *args: {"replay": (ops, ["-n", "n.net.xml"])} if mode == "random" else None)
    counts = {'*"replay.pkl 5"': "9,000,000", '*"replay.pkl 2"': "1,250,000"}  # all five ops, and up to the first step
    monkeypatch.setenv("PATH", f"{fake_valgrind(tmp_path, {}, refs_by_pattern=counts)}:{Path(sys.executable).parent}")
    network = {"net": "n.net.xml", "routes": "r.rou.xml", "sumo_args": []}
    assert instructions.count_read_floor(network, 15.0, 0, str(tmp_path / "floor")) == 7_750_000
    assert pickle.loads((tmp_path / "floor" / "replay.pkl").read_bytes()) == (ops, ["-n", "n.net.xml"])


def test_the_taking_count_is_the_whole_taking_less_none(tmp_path, monkeypatch):
    from sb3_tsc.benchmark import instructions, timing

    recording = tmp_path / "floor" / "replay.pkl"
    monkeypatch.setattr(timing, "in_child", lambda fn, *args: 720 if fn is instructions.keep_results else None)
    counts = {'*"results.pkl 720"': "3,500,000", '*"results.pkl 0"': "1,000,000"}  # every kept step, and none
    monkeypatch.setenv("PATH", f"{fake_valgrind(tmp_path, {}, refs_by_pattern=counts)}:{Path(sys.executable).parent}")
    network = {"net": "n.net.xml", "routes": "r.rou.xml", "sumo_args": []}
    assert instructions.count_taking(recording, network, 3600.0, 0) == 2_500_000


def test_taking_keys_every_waiting_by_vehicle_and_keeps_the_sensed_ones_entry():
    from traci import constants as tc

    from sb3_tsc.benchmark.instructions import take_every_vehicle

    def vehicle(lane: str, wait_s: float) -> dict:
        return {tc.VAR_LANE_ID: lane, tc.VAR_LANEPOSITION: 3.0, tc.VAR_SPEED: 0.0, tc.VAR_ACCUMULATED_WAITING_TIME: wait_s}

    sensed = {"a_0": ((0, -1.0),), "b_1": ((1, 20.0), (2, 0.0))}
    step = {"v1": vehicle("a_0", 4.0), "v2": vehicle(":j_0_0", 0.0), "v3": vehicle("b_1", 2.5)}
    waits, zones, entered = take_every_vehicle(step, sensed, {"v1": 1.0, "v2": 0.0, "v9": 7.0})
    assert waits == {"v1": 4.0, "v2": 0.0, "v3": 2.5}
    assert zones == [((0, -1.0),), None, ((1, 20.0), (2, 0.0))]
    assert entered == {"v1": 1.0, "v3": 2.5}  # v1 kept its entry, v3 enters now, v2 is on no sensed lane, v9 left


def test_only_the_chosen_networks_are_built_in_their_order(tmp_path):
    from sb3_tsc.benchmark.networks import benchmark_networks

    chosen = benchmark_networks(tmp_path, 600.0, 0, peer=False, only=["spider", "thesis", "cologne8"])
    assert list(chosen) == ["thesis grid 4x4, test demand", "spider 6x3, trips"]  # the RESCO map only beside the peer
    assert all(Path(n["net"]).is_file() and Path(n["routes"]).is_file() for n in chosen.values())
    assert not (tmp_path / "two-way").exists() and not (tmp_path / "random").exists()


def test_the_benchmark_imports_no_traci_before_the_peer_sets_libsumo():
    # sumo-rl runs on libsumo only when traci is first imported after LIBSUMO_AS_TRACI is set;
    # a traci imported with the benchmark would leave the peer on TraCI's sockets
    code = "import sys, pkgutil, importlib, sb3_tsc.benchmark as b\n"
    code += "[importlib.import_module(f'sb3_tsc.benchmark.{m.name}') for m in pkgutil.iter_modules(b.__path__)]\n"
    code += "print(sorted(m for m in sys.modules if m.split('.')[0] in ('traci', 'libsumo', 'sumo_rl')))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "[]", proc.stderr
