"""What a training loop is handed: the run, where it stands, and how to build its envs."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.modes import TrainingMode, training_mode
from sb3_tsc.scenario import ScenarioConfig


@dataclass
class TrainingRun:
    """A training run as its loop sees it.

    Parameters
    ----------
    config:
        The run's configuration.
    run_dir:
        Its folder.
    state:
        The runner state of the checkpoint it resumes from (None when fresh).
    checkpoint:
        That checkpoint's folder (None when fresh).
    progress:
        Show a progress bar per episode.
    echo:
        Print one line per finished episode.
    factory:
        Builds the env stacks.
    """

    config: TrainConfig
    run_dir: Path
    state: dict[str, Any] | None
    checkpoint: Path | None
    progress: bool
    echo: bool
    factory: EnvFactory

    @property
    def scenario(self) -> ScenarioConfig:
        """What the run simulates: its saved scenario, or its grid with the train demand."""
        return self.config.training_scenario()

    @property
    def mode(self) -> TrainingMode:
        """How the run trains (chosen from its configuration)."""
        return training_mode(self.config)

    @property
    def first_episode(self) -> int:
        """Index of the next episode to train."""
        return self.state["episodes_done"] if self.state else 0

    @property
    def purge_step(self) -> int | None:
        """TensorBoard drops events after this control step when resuming (None when fresh)."""
        return self.state["global_step"] if self.checkpoint is not None else None
