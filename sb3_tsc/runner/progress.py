"""What a training run shows while it runs: a progress bar per episode and one line per episode."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from sb3_tsc.runner.checkpoint import folder_size_bytes
from sb3_tsc.runner.config import TrainConfig


def episode_line(summary: dict[str, Any], config: TrainConfig, checkpoint: Path | None = None) -> str:
    """One line for a finished training episode (with the checkpoint's size if it holds buffers)."""
    line = (
        f"episode {summary['episode'] + 1}/{config.episodes}: avg delay {summary['mean_avg_delay_s']:.1f} s, "
        f"queue {summary['mean_queue_veh']:.1f} veh, fuel {summary['mean_fuel_ml_s']:.1f} ml/s, "
        f"throughput {summary['throughput_veh_h']:.0f} veh/h, reward {summary['reward_sum']:.0f}, "
        + (f"epsilon {summary['epsilon']:.3f}, " if summary.get("epsilon") is not None else "")  # PPO has none
        + f"{summary['wall_s']:.0f} s"
    )
    if config.save_replay_buffers and checkpoint is not None:
        line += f", checkpoint with replay buffers {folder_size_bytes(checkpoint) / 1e6:.0f} MB"
    return line


class EpisodeBar:
    """A tqdm bar over the simulated seconds of an episode (nothing when ``progress`` is off).

    Parameters
    ----------
    progress:
        Show the bar.
    config:
        The run (episode length, episodes, warm-up).
    episode:
        Index of the (first) episode shown.
    workers:
        Simulations running at once (shown when more than one).
    """

    def __init__(self, progress: bool, config: TrainConfig, episode: int, workers: int = 1) -> None:
        self.workers = workers
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(
                total=config.env.episode_s,
                initial=config.env.warmup_s,
                unit="sim s",
                desc=f"episode {episode + 1}/{config.episodes}",
                leave=False,
                disable=None,  # no bar when the output is not a terminal (a log would fill with redraws)
            )

    def update(self, step: Any, exploration_rate: Callable[[], float] | None) -> None:
        """Show a step (``elapsed_s``, ``avg_delay_s``); epsilon (None: learners without one) every 100 simulated s."""
        bar = self.bar
        if bar is None:
            return
        bar.n = step.elapsed_s
        if int(step.elapsed_s) % 100 == 0:
            postfix = {"eps": f"{exploration_rate():.3f}"} if exploration_rate is not None else {}
            postfix["delay"] = f"{step.avg_delay_s:.0f}s"
            if self.workers > 1:
                postfix["workers"] = self.workers
            bar.set_postfix(postfix, refresh=False)
        bar.refresh()

    def __enter__(self) -> "EpisodeBar":
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.close()
