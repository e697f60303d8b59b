"""Networks made at test time with SUMO's own tools: stages, neighbours and spaces read from the
net file, and a short training and evaluation on each, independent and shared."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sb3_tsc.env.topology import read_traffic_lights
from sb3_tsc.scenario.generated import generate_network, random_trips

ROOT = Path(__file__).resolve().parents[1]
NETWORKS = {
    # a random network whose junctions closer than 45 m share one light (up to 7 stages)
    "random-joined": ["--rand", "--rand.iterations", "60", "--rand.min-distance", "40", "--default.lanenumber", "2", "--tls.guess", "true", "--tls.join", "true", "--tls.join-dist", "45", "--seed", "5"],
    # rings and arms: 3 to 6 approaches, 2 to 6 stages
    "spider": ["--spider", "--spider.arm-number", "6", "--spider.circle-number", "2", "--spider.space-radius", "150", "--default.lanenumber", "2", "--default-junction-type", "traffic_light", "--tls.guess", "true", "--no-turnarounds", "true"],
}


@pytest.fixture(scope="module", params=list(NETWORKS))
def network(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp(request.param)
    net = generate_network(folder / "net.net.xml", NETWORKS[request.param])
    return net, random_trips(net, folder / "trips.rou.xml", 500.0, 1.0, seed=0)


def test_spaces_and_neighbours_come_from_the_net_file(network):
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner import make_env
    from sb3_tsc.scenario import FileScenario
    from sb3_tsc.wrappers import apply_scheme

    net, routes = network
    lights = read_traffic_lights(net)
    assert len({len(s.stages) for s in lights.values()}) > 1  # lights differ, unlike the grid
    env = apply_scheme(make_env(FileScenario(net_file=net, route_files=[routes]), EnvConfig(episode_s=400.0, warmup_s=0.0)), "s2rl")
    try:
        for agent, spec in lights.items():
            own = 2 * len(spec.incoming_lanes) + len(spec.stages) + 1
            neighbours = env.unwrapped.neighbours[agent]
            assert set(neighbours) <= set(lights) and agent not in neighbours
            assert env.observation_space(agent).shape == (own + sum(2 * len(lights[n].incoming_lanes) + len(lights[n].stages) + 1 for n in neighbours),)
            assert env.action_space(agent).n == len(spec.stages)
    finally:
        env.close()


@pytest.mark.parametrize("learners,scheme", [("independent", "s2r2l"), ("shared", "s2rl")])
def test_a_short_training_and_evaluation(network, learners, scheme, tmp_path):
    net, routes = network
    run = tmp_path / "run"
    common = ["--net", str(net), "--routes", str(routes), "--warmup-s", "100", "--no-progress"]
    train = [sys.executable, str(ROOT / "experiments" / "run.py"), "train", "--scheme", scheme, "--learners", learners, "--episodes", "1", "--seconds", "400", "--out", str(run), *common]
    proc = subprocess.run(train, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    evaluate = [sys.executable, str(ROOT / "experiments" / "run.py"), "evaluate", "--checkpoint", str(run), "--seconds", "300", "--out", str(tmp_path / "eval"), "--no-progress"]
    proc = subprocess.run(evaluate, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "eval" / "summary.json").read_text())
    assert summary["arrived"] > 0 and set(summary["intersections"]) == set(read_traffic_lights(net))
