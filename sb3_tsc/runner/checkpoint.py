"""Atomic checkpoints: all learners (SB3's own zip format), optionally their replay buffers, and
the runner's state (episodes done, control steps, random states, config, and ``algorithm``:
``dqn`` when absent, or ``ppo``, whose learners load as SB3's ``PPO``).

A checkpoint is written into a hidden temporary folder and renamed into place; only then does
``checkpoints/LATEST`` (itself replaced atomically) point to it. A crash at any moment leaves the
previous checkpoint intact and readable.
"""

from __future__ import annotations

import os
import pickle
import random
import shutil
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from sb3_tsc.errors import CheckpointError, ConfigError
from sb3_tsc.learners import PrioritizedDQN, SpacesOnlyEnv
from sb3_tsc.metrics import atomic_write_text

ALGORITHM_KEY = "algorithm"
"""Runner-state key naming the learners' algorithm (absent in the checkpoints of DQN runs)."""


def random_states() -> dict[str, Any]:
    return {"numpy": np.random.get_state(), "torch": th.get_rng_state(), "python": random.getstate()}


def restore_random_states(states: dict[str, Any]) -> None:
    np.random.set_state(states["numpy"])
    th.set_rng_state(states["torch"])
    random.setstate(states["python"])


def save_checkpoint(
    run_dir: Path,
    episodes_done: int,
    learners: dict[str, PrioritizedDQN],
    runner_state: dict[str, Any],
    save_buffers: bool = False,
) -> Path:
    """Write checkpoint ``episode-<episodes_done>`` and point ``LATEST`` to it; return its folder."""
    root = Path(run_dir) / "checkpoints"
    root.mkdir(parents=True, exist_ok=True)
    name = f"episode-{episodes_done:04d}"
    tmp = root / f".{name}.tmp"
    if tmp.exists():
        shutil.rmtree(tmp)
    (tmp / "learners").mkdir(parents=True)
    for agent, model in learners.items():
        model.save(tmp / "learners" / f"{agent}.zip")
        if save_buffers and hasattr(model, "save_replay_buffer"):  # on-policy learners have none
            (tmp / "buffers").mkdir(exist_ok=True)
            model.save_replay_buffer(tmp / "buffers" / f"{agent}.pkl")
    # SB3 reseeds a loaded model's action space from its seed; keep where exploration had got to.
    # A runner that saves after the moment to resume from passes that moment's states in runner_state.
    space_states = {agent: model.action_space.np_random.bit_generator.state for agent, model in learners.items()}
    with (tmp / "runner_state.pkl").open("wb") as f:
        pickle.dump({"random": random_states(), "action_space_rng": space_states, **runner_state, "episodes_done": episodes_done}, f)
    final = root / name
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    atomic_write_text(root / "LATEST", name + "\n")
    for old in root.iterdir():  # keep only the newest checkpoint (buffers can be large)
        if old.is_dir() and old.name != name:
            shutil.rmtree(old, ignore_errors=True)
    return final


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The newest complete checkpoint of a run, or None."""
    pointer = Path(run_dir) / "checkpoints" / "LATEST"
    if not pointer.is_file():
        return None
    folder = pointer.parent / pointer.read_text().strip()
    return folder if (folder / "runner_state.pkl").is_file() else None


def resolve_checkpoint(path: str | Path) -> Path:
    """Accept a run folder, its ``checkpoints/`` folder or one checkpoint folder."""
    path = Path(path)
    if (path / "runner_state.pkl").is_file():
        return path
    for candidate in (path, path.parent):
        found = latest_checkpoint(candidate)
        if found is not None:
            return found
    raise ConfigError(f"no checkpoint found in '{path}'; give a training run folder (it holds checkpoints/LATEST)")


# what a truncated or foreign file raises when unpickled or unzipped
_UNREADABLE = (pickle.UnpicklingError, EOFError, AttributeError, ImportError, IndexError, KeyError, ValueError, RuntimeError, zipfile.BadZipFile, OSError)


def load_runner_state(checkpoint: Path) -> dict[str, Any]:
    path = Path(checkpoint) / "runner_state.pkl"
    try:
        with path.open("rb") as f:
            state = pickle.load(f)
    except _UNREADABLE as exc:
        raise CheckpointError(f"'{path}' cannot be read ({type(exc).__name__}: {exc}); resume from an earlier checkpoints/episode-NNNN or train again") from None
    if not isinstance(state, dict) or "config" not in state:
        raise CheckpointError(f"'{path}' is not a runner state of sb3-tsc; give a checkpoint folder written by train")
    return state


def load_learners(checkpoint: Path, spaces: dict[str, tuple[Any, Any]], load_buffers: bool = True) -> dict[str, Any]:
    """Load every learner of a checkpoint (DQN or PPO, as its runner state says); ``spaces`` maps
    its name to (observation, action) space."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    state = load_runner_state(checkpoint)
    space_states = state.get("action_space_rng", {})
    model_class = PPO if state.get(ALGORITHM_KEY, "dqn") == "ppo" else PrioritizedDQN
    learners = {}
    for name, (obs_space, act_space) in spaces.items():
        path = Path(checkpoint) / "learners" / f"{name}.zip"
        if not path.is_file():
            raise ConfigError(f"checkpoint '{checkpoint}' has no learner '{name}'; it belongs to another scenario or mode")
        try:
            model = model_class.load(path, env=SpacesOnlyEnv(obs_space, act_space), device="cpu")
        except ValueError as exc:  # SB3 refuses spaces that differ from the saved ones
            if "spaces do not match" in str(exc).lower():
                raise CheckpointError(f"learner '{name}' of checkpoint '{checkpoint}' does not fit this scenario ({exc}); use the scenario it was trained on") from None
            raise CheckpointError(f"learner file '{path}' cannot be read ({exc}); resume from an earlier checkpoint or train again") from None
        except _UNREADABLE as exc:
            raise CheckpointError(f"learner file '{path}' cannot be read ({type(exc).__name__}: {exc}); resume from an earlier checkpoint or train again") from None
        model.set_logger(Logger(folder=None, output_formats=[]))
        buffer = Path(checkpoint) / "buffers" / f"{name}.pkl"
        if load_buffers and buffer.is_file() and hasattr(model, "load_replay_buffer"):
            try:
                model.load_replay_buffer(buffer)
            except _UNREADABLE as exc:
                raise CheckpointError(f"replay buffer '{buffer}' cannot be read ({type(exc).__name__}: {exc}); resume from an earlier checkpoint") from None
        model.policy.set_training_mode(False)
        if name in space_states:
            model.action_space.np_random.bit_generator.state = space_states[name]
        learners[name] = model
    return learners


def folder_size_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in Path(folder).rglob("*") if p.is_file())
