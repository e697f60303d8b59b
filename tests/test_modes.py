"""Training modes: each (algorithm, learners) pair is one registered mode, chosen once from the config.

A toy mode (learners that act uniformly at random and never learn) is added in one place below,
the ``register_mode`` call of :func:`toy_mode`, and trained, resumed and evaluated on the fake env
(tests/fake_env.py) by the same runner as the built-in modes.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fake_env import AGENTS, FakeSignalEnv

from sb3_tsc.errors import ConfigError
from sb3_tsc.runner import EnvFactory, TrainConfig, checkpoint_config, evaluate, train
from sb3_tsc.runner.checkpoint import latest_checkpoint, load_runner_state
from sb3_tsc.runner.config import ALGORITHMS
from sb3_tsc.runner.modes import ALGORITHM_KEY, MODES, TrainingMode, find_mode, register_mode, saved_mode, training_mode
from sb3_tsc.runner.rounds import close_round, train_rounds
from sb3_tsc.runner.validation import Validator

FAKE = EnvFactory(env_class=FakeSignalEnv, warmup_controller=None)
STEPS = 20  # (400 - 300) s / 5 s


# --- the toy mode: everything it needs -------------------------------------------------------


class RandomLearner:
    """Acts uniformly at random from its own seeded action space; never learns."""

    def __init__(self, action_space: Any, seed: int) -> None:
        self.seed = seed
        self.action_space = type(action_space)(action_space.n)
        self.action_space.seed(seed)
        self.policy = self  # what loading calls set_training_mode on

    def act(self, _obs: np.ndarray) -> int:
        return int(self.action_space.sample())

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps({"seed": self.seed, "n": int(self.action_space.n)}))

    @classmethod
    def load(cls, path: Path, env: Any, device: str) -> "RandomLearner":
        return cls(env.action_space, json.loads(Path(path).read_text())["seed"])

    def set_parameters(self, path: str, exact_match: bool, device: str) -> None:
        self.seed = json.loads(Path(path).read_text())["seed"]

    def set_logger(self, logger: Any) -> None:
        pass

    def set_training_mode(self, mode: bool) -> None:
        pass


class RandomSide:
    """The toy learners' side of the lockstep loop."""

    pipelined = False
    exploration_rate = None

    def __init__(self, run: Any, learners: dict[str, RandomLearner], logger: Any, global_step: int, agents: list[str]) -> None:
        self.config, self.run_dir, self.logger, self.learners, self.global_step = run.config, run.run_dir, logger, learners, global_step
        self.mode = run.mode
        self.validator = Validator(run.config, run.run_dir, run.scenario, run.factory, (run.state or {}).get("best_validation"))

    def choose(self, observations: list[dict]) -> list[dict[str, int]]:
        return [{a: learner.act(obs[a]) for a, learner in self.learners.items()} for obs in observations]

    def observe(self, obs: list[dict], actions: list[dict], steps: list) -> None:
        self.global_step += len(steps)

    def end_episodes(self, sims: Any, steps: list, episodes_done: int, wall_s: float, echo: bool) -> list[dict[str, Any]]:
        summaries = [{**step.summary, "epsilon": None, "global_step": self.global_step, "wall_s": wall_s} for step in steps]
        state = {"global_step": self.global_step, "config": self.config.to_dict(), **self.mode.state_tags(), "agents": list(self.learners)}
        close_round(self, sims, summaries, dict(self.learners), state, episodes_done, echo)
        return summaries


class RandomMode(TrainingMode):
    """Independent learners acting uniformly at random; greedy acting draws from the episode's seed."""

    algorithm = "random"
    model_class = RandomLearner

    def __init__(self) -> None:
        self.greedy_calls: list[tuple[list[str], int]] = []

    def train(self, run: Any, learner_factory: Any) -> list[dict[str, Any]]:
        def build(spaces: dict) -> tuple[dict[str, RandomLearner], int]:
            if run.checkpoint is not None:
                from sb3_tsc.runner.checkpoint import load_learners

                return load_learners(run.checkpoint, spaces, load_buffers=False), run.state["global_step"]
            return {a: RandomLearner(spaces[a][1], run.config.learner_seed(k)) for k, a in enumerate(spaces)}, 0

        return train_rounds(run, build, RandomSide)

    def blank_learner(self, index: int, spaces: tuple, config: TrainConfig, network: dict) -> RandomLearner:
        return RandomLearner(spaces[1], config.learner_seed(index))

    def greedy(self, learners: dict, agents: list[str], config: TrainConfig, seed: int):
        self.greedy_calls.append((sorted(learners), seed))
        rng = np.random.default_rng(seed)
        return lambda obs: {a: int(rng.integers(learners[a].action_space.n)) for a in agents}


@pytest.fixture
def toy_mode():
    mode = register_mode(RandomMode())  # the one place the toy mode is added
    yield mode
    del MODES[(mode.algorithm, mode.learners)]
    ALGORITHMS.remove(mode.algorithm)


# --- the tests -------------------------------------------------------------------------------


def config(**changes) -> TrainConfig:
    settings = dict(scheme="idql", episodes=2, seed=4, env={"episode_s": 400.0}, learner={"learning_starts": 4, "train_freq": 2, "batch_size": 4, "buffer_size": 200})
    return TrainConfig().with_overrides(**{**settings, **changes})


def rows(run: Path) -> list[dict[str, str]]:
    with (run / "episodes.csv").open() as f:
        return list(csv.DictReader(f))


def test_every_built_in_pair_has_its_mode():
    for algorithm in ("dqn", "ppo"):
        for learners in ("independent", "shared"):
            mode = training_mode(config(algorithm=algorithm, learners=learners))
            assert (mode.algorithm, mode.learners) == (algorithm, learners)
            assert mode.learner_names(AGENTS) == (["shared"] if learners == "shared" else AGENTS)
    assert training_mode(config(algorithm="ppo", learners="shared")).pads_training_stack
    assert not training_mode(config(learners="shared")).pads_training_stack  # SB3's VecEnv pads the shared DQN's observations
    assert saved_mode({"mode": "independent"}).algorithm == "dqn"  # DQN checkpoints name no algorithm
    assert saved_mode({"mode": "shared", ALGORITHM_KEY: "ppo"}) is find_mode("ppo", "shared")


def test_an_unregistered_algorithm_is_refused():
    with pytest.raises(ConfigError, match="unknown algorithm 'random'"):
        config(algorithm="random")


def test_a_toy_mode_trains_resumes_and_evaluates_through_the_runner(tmp_path, toy_mode):
    run = tmp_path / "run"
    summaries = train(config(algorithm="random", validation_every=1), run, progress=False, echo=False, factory=FAKE)
    table = rows(run)
    assert [s["episode"] for s in summaries] == [0, 1] and [r["episode"] for r in table] == ["0", "1"]
    assert [int(r["global_step"]) for r in table] == [STEPS, 2 * STEPS] and all(r["epsilon"] == "" for r in table)
    assert all(r["val_trip_delay_s"] != "" for r in table)
    validation_seed = config().validation_seed
    assert toy_mode.greedy_calls == [(AGENTS, validation_seed)] * 2  # validation acts through the mode

    ckpt = latest_checkpoint(run)
    assert sorted(p.name for p in (ckpt / "learners").iterdir()) == [f"{a}.zip" for a in AGENTS]
    state = load_runner_state(ckpt)
    assert state["mode"] == "independent" and state[ALGORITHM_KEY] == "random" and state["agents"] == AGENTS
    assert saved_mode(state) is toy_mode

    train(None, run, resume=True, episodes=3, progress=False, echo=False, factory=FAKE)
    assert [int(r["global_step"]) for r in rows(run)] == [STEPS, 2 * STEPS, 3 * STEPS]

    evaluation = checkpoint_config(run, env={"episode_s": 400.0, "seed": 2})
    assert evaluation.name == "idql-random"
    summary = evaluate(evaluation, tmp_path / "eval", progress=False, factory=FAKE)
    assert summary["control_steps"] == STEPS
    assert toy_mode.greedy_calls[-1] == (AGENTS, 2)  # evaluation acts through the same function
    # the fake env's time loss is the number of agents missing their target: the seeded uniform draws decide it
    rng = np.random.default_rng(2)
    missed = sum(int(rng.integers(2)) != (step + k) % 2 for step in range(STEPS) for k in range(len(AGENTS)))
    assert summary["trip_delay_s"] == pytest.approx(missed / STEPS, abs=1e-6)
