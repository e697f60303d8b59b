"""Atomic checkpoints: all learners (SB3's own zip format), optionally their replay buffers, and
the runner's state (episodes done, control steps, random states, config, and ``algorithm``:
``dqn`` when absent, or ``ppo``, whose learners load as SB3's ``PPO``).

A checkpoint is written into a hidden temporary folder and renamed into place; only then does
``checkpoints/LATEST`` (itself replaced atomically) point to it. A crash at any moment leaves the
previous checkpoint intact and readable.

The runner state is plain data (``runner_state.json`` and ``runner_state.npz``, see
:mod:`sb3_tsc.runner.state_codec`): reading it runs no code. Evaluating a checkpoint
(:func:`load_weights`) reads only the learners' weights. Resuming (:func:`load_learners`) loads
SB3's zips and replay buffers, which unpickle: resume only runs you trust. Checkpoints written
before (``runner_state.pkl``) are converted once with ``python -m sb3_tsc.runner.checkpoint
convert DIR``, the only place that still unpickles a runner state.
"""

from __future__ import annotations

import json
import os
import pickle
import random
import re
import shutil
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from sb3_tsc.errors import CheckpointError, ConfigError
from sb3_tsc.learners import PrioritizedDQN, SpacesOnlyEnv
from sb3_tsc.metrics import atomic_write_text
from sb3_tsc.runner import state_codec
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.modes import saved_mode, training_mode
STATE_FILE, ARRAYS_FILE, LEGACY_FILE = "runner_state.json", "runner_state.npz", "runner_state.pkl"
BEST_FILE = "best.json"
CONVERT = "python -m sb3_tsc.runner.checkpoint convert"
_NAME = re.compile(r"episode-\d{4,}")


def random_states() -> dict[str, Any]:
    return {"numpy": np.random.get_state(), "torch": th.get_rng_state(), "python": random.getstate()}


def restore_random_states(states: dict[str, Any]) -> None:
    try:
        np.random.set_state(states["numpy"])
        th.set_rng_state(states["torch"])
        random.setstate(states["python"])
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise CheckpointError(f"the random states of the checkpoint cannot be restored ({type(exc).__name__}: {exc}); resume from an earlier checkpoint or train again") from None


def write_state(folder: Path, state: dict[str, Any]) -> None:
    """Write a runner state into a checkpoint folder (the JSON last: its presence marks it whole)."""
    text, arrays = state_codec.dump(state)
    tmp = Path(folder) / (ARRAYS_FILE + ".tmp")
    tmp.write_bytes(arrays)
    os.replace(tmp, Path(folder) / ARRAYS_FILE)
    atomic_write_text(Path(folder) / STATE_FILE, text)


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
    write_state(tmp, {"random": random_states(), "action_space_rng": space_states, **runner_state, "episodes_done": episodes_done})
    final = root / name
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    atomic_write_text(root / "LATEST", name + "\n")
    for old in root.iterdir():  # keep only the newest checkpoint (buffers can be large)
        if old.is_dir() and old.name != name:
            shutil.rmtree(old, ignore_errors=True)
    return final


def _whole(folder: Path) -> bool:
    """True for a checkpoint folder with its runner state; a legacy one is refused with the way to convert it."""
    if (folder / STATE_FILE).is_file():
        return True
    if (folder / LEGACY_FILE).is_file():
        raise CheckpointError(f"'{folder}' is a checkpoint of the old format ({LEGACY_FILE}, which would be unpickled); if you trust it, convert it once with: {CONVERT} {folder}")
    return False


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The newest complete checkpoint of a run, or None when it has none at all.

    ``LATEST`` names it; without ``LATEST`` (a crash before the first was written) the newest
    complete ``episode-NNNN`` folder counts.
    """
    root = Path(run_dir) / "checkpoints"
    pointer = root / "LATEST"
    if pointer.is_file():
        name = pointer.read_bytes().decode("ascii", "replace").strip()  # junk bytes cannot match a name
        if not _NAME.fullmatch(name):
            raise CheckpointError(f"'{pointer}' does not name a checkpoint; write the name of the newest folder beside it (e.g. episode-0003) into it, or train into another --out")
        if _whole(root / name):
            return root / name
    folders = sorted(p for p in root.glob("episode-*") if p.is_dir() and _NAME.fullmatch(p.name)) if root.is_dir() else []
    for folder in reversed(folders):
        if _whole(folder):
            return folder
    if pointer.is_file():
        raise CheckpointError(f"'{pointer}' names '{name}', which is missing or incomplete, and no other checkpoint is whole; train into another --out")
    return None


def is_best_folder(path: Path) -> bool:
    """True for a run's ``best/`` folder: the learners of its best validation and ``best.json``."""
    return (path / BEST_FILE).is_file() and (path / "learners").is_dir()


def resolve_checkpoint(path: str | Path) -> Path:
    """Accept a run folder (its latest checkpoint), its ``checkpoints/`` folder, one checkpoint
    folder, or its ``best/`` folder (the learners of the best validation)."""
    path = Path(path)
    if path.is_dir() and _NAME.fullmatch(path.name) and _whole(path):
        return path
    if path.is_dir() and is_best_folder(path):
        return path
    if path.name == "best" and (path.parent / "checkpoints").is_dir():
        raise ConfigError(
            f"'{path}' holds no best learners (best.json and learners/): a run keeps them only when it validates "
            "(--validation-every K); give the run folder to evaluate its latest checkpoint"
        )
    for candidate in (path, path.parent):
        found = latest_checkpoint(candidate)
        if found is not None:
            return found
    raise ConfigError(f"no checkpoint found in '{path}'; give a training run folder (it holds checkpoints/LATEST)")


# what a truncated or foreign file raises when unpickled or unzipped
_UNREADABLE = (pickle.UnpicklingError, EOFError, AttributeError, ImportError, IndexError, KeyError, ValueError, RuntimeError, zipfile.BadZipFile, OSError)


def load_runner_state(checkpoint: Path) -> dict[str, Any]:
    """The runner state of a checkpoint folder (plain data: nothing in it can run code)."""
    path = Path(checkpoint) / STATE_FILE
    if not path.is_file() and is_best_folder(Path(checkpoint)):
        return best_state(Path(checkpoint))
    if not path.is_file():
        _whole(Path(checkpoint))  # a legacy checkpoint: say how to convert it
    try:
        state = state_codec.load(path.read_text(encoding="utf-8"), (Path(checkpoint) / ARRAYS_FILE).read_bytes())
    except (ValueError, KeyError, TypeError, EOFError, RuntimeError, AssertionError, zipfile.BadZipFile, OSError) as exc:
        raise CheckpointError(f"'{path}' cannot be read ({type(exc).__name__}: {' '.join(str(exc).split())[:200]}); resume from an earlier checkpoints/episode-NNNN or train again") from None
    done = state.get("episodes_done") if isinstance(state, dict) else None
    if not isinstance(state, dict) or not isinstance(state.get("config"), dict) or not isinstance(done, int) or isinstance(done, bool) or done < 0:
        raise CheckpointError(f"'{path}' is not a runner state of sb3-tsc (it needs a config table and episodes_done); give a checkpoint folder written by train")
    return state


def best_state(best: Path) -> dict[str, Any]:
    """What evaluating a ``best/`` folder needs of a runner state: the run's configuration (from
    its latest checkpoint beside ``best/``) and the episodes trained when it was kept (``best.json``)."""
    latest = latest_checkpoint(best.parent)
    try:
        kept = json.loads((best / BEST_FILE).read_text())
        done = kept["episodes_done"]
        if latest is None:
            raise FileNotFoundError("the run has no checkpoint beside best/")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(
            f"the best learners in '{best}' cannot be matched to their run ({type(exc).__name__}: {exc}); "
            "they need best.json and the run's checkpoints/ beside best/; evaluate a checkpoint of the run instead"
        ) from None
    return {"config": load_runner_state(latest)["config"], "episodes_done": done, "best_validation": kept}


def saved_config(state: dict[str, Any], checkpoint: Path) -> TrainConfig:
    """The training configuration a runner state holds (one-line errors for a damaged one)."""
    try:
        return TrainConfig.from_saved(state["config"])
    except ConfigError as exc:
        raise CheckpointError(f"the configuration saved in '{checkpoint}' is invalid ({exc}); give a checkpoint written by train") from None
    except (TypeError, ValueError, AttributeError, KeyError) as exc:
        raise CheckpointError(f"the configuration saved in '{checkpoint}' cannot be read ({type(exc).__name__}: {exc}); give a checkpoint written by train") from None


def _learner_file(checkpoint: Path, name: str) -> Path:
    path = Path(checkpoint) / "learners" / f"{name}.zip"
    if not path.is_file():
        raise ConfigError(f"checkpoint '{checkpoint}' has no learner '{name}'; it belongs to another scenario or mode")
    return path


def load_learners(checkpoint: Path, spaces: dict[str, tuple[Any, Any]], load_buffers: bool = True) -> dict[str, Any]:
    """Load every learner of a checkpoint (DQN or PPO, as its runner state says) with SB3's
    ``load`` (it unpickles: for resuming runs you trust); ``spaces`` maps its name to
    (observation, action) space."""
    from stable_baselines3.common.logger import Logger

    state = load_runner_state(checkpoint)
    space_states = state.get("action_space_rng", {})
    model_class = saved_mode(state).model_class
    learners = {}
    for name, (obs_space, act_space) in spaces.items():
        path = _learner_file(checkpoint, name)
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


def _described_network(path: Path) -> dict[str, Any]:
    """The network settings a learner's zip describes in plain JSON (SB3 writes each entry of
    ``policy_kwargs`` readably beside its pickled copy, which is never read here)."""
    try:
        with zipfile.ZipFile(path) as archive:
            described = json.loads(archive.read("data")).get("policy_kwargs", {})
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, AttributeError):
        return {}  # set_parameters reports the damage
    keys = ("features_extractor_kwargs", "net_arch")
    return {k: described[k] for k in keys if isinstance(described, dict) and isinstance(described.get(k), (dict, list))}


def load_weights(checkpoint: Path, spaces: dict[str, tuple[Any, Any]], config: TrainConfig) -> dict[str, Any]:
    """The learners of a checkpoint for evaluation: built afresh from ``config`` (as training built
    them, in ``spaces``' order), only their weights read from the zips (SB3's ``set_parameters``:
    tensors loaded with ``weights_only``, nothing unpickled)."""
    from stable_baselines3.common.logger import Logger

    mode = training_mode(config)
    learners = {}
    for k, (name, agent_spaces) in enumerate(spaces.items()):
        path = _learner_file(checkpoint, name)
        # as training built it (same seed, so the same draws from the global generators); the
        # zip's own description of the network: learners saved before a setting existed keep their layout
        model = mode.blank_learner(k, agent_spaces, config, _described_network(path))
        try:
            model.set_parameters(str(path), exact_match=True, device="cpu")
        except (RuntimeError, ValueError, KeyError, pickle.UnpicklingError, EOFError, zipfile.BadZipFile, OSError) as exc:
            text = " ".join(str(exc).split())[:300]
            if "size mismatch" in text or "Missing key" in text or "Unexpected key" in text:
                raise CheckpointError(f"learner '{name}' of checkpoint '{checkpoint}' does not fit this scenario ({text}); use the scenario it was trained on") from None
            raise CheckpointError(f"learner file '{path}' cannot be read ({type(exc).__name__}: {text}); use an earlier checkpoint or train again") from None
        model.set_logger(Logger(folder=None, output_formats=[]))
        model.policy.set_training_mode(False)
        learners[name] = model
    return learners


def folder_size_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in Path(folder).rglob("*") if p.is_file())


def convert(folder: str | Path) -> list[Path]:
    """Rewrite every ``runner_state.pkl`` under ``folder`` in the plain-data format; return the
    checkpoint folders converted.

    Migration of checkpoints written before the runner state was plain data. This unpickles each
    file (which can run code): convert only checkpoints you trust.
    """
    done = []
    for legacy in sorted(Path(folder).rglob(LEGACY_FILE)):
        with legacy.open("rb") as f:
            state = pickle.load(f)  # trusted by whoever converts it
        write_state(legacy.parent, state)
        legacy.unlink()
        done.append(legacy.parent)
    return done


def main(argv: list[str]) -> int:
    """``convert DIR``: the migration of :func:`convert` from the command line."""
    if len(argv) != 2 or argv[0] != "convert" or not Path(argv[1]).is_dir():
        print(f"usage: {CONVERT} DIR  (DIR: a folder of checkpoints you trust; their runner_state.pkl files are rewritten)", file=sys.stderr)
        return 2
    converted = convert(argv[1])
    print("".join(f"converted: {path}\n" for path in converted) + f"{len(converted)} checkpoint(s) converted")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
