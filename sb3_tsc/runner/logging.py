"""TensorBoard scalars and the per-episode CSV, with the same tags for every scheme and mode.

Tags: ``episode/avg_delay_s``, ``episode/queue_veh``, ``episode/fuel_ml_s``,
``episode/throughput_veh_h``, ``episode/reward_sum``, ``episode/dropped`` and, on validated episodes,
``validation/avg_delay_s``, ``validation/trip_delay_s``, ``validation/queue_veh``,
``validation/throughput_veh_h`` (step: episode) and per
learner ``losses/<agent>/loss``, ``losses/<agent>/td_error_abs``, ``charts/<agent>/q_mean``,
``charts/<agent>/epsilon``, ``charts/<agent>/per_beta`` (step: control steps since the start;
each point the mean over the learner's last :data:`LEARNER_POINT_UPDATES` learning steps, or
fewer at an episode's end: one point per update would cost more than the update);
PPO learners instead log ``losses/<agent>/{loss,policy_gradient_loss,value_loss,entropy_loss}`` and
``charts/<agent>/{approx_kl,clip_fraction,explained_variance}`` at every update.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from sb3_tsc.metrics import atomic_write_text

EPISODE_COLUMNS = [
    "episode",
    "sumo_seed",
    "mean_avg_delay_s",
    "mean_queue_veh",
    "mean_fuel_ml_s",
    "throughput_veh_h",
    "arrived",
    "dropped",
    "backlog_end",
    "reward_sum",
    "epsilon",
    "global_step",
    "wall_s",
    "val_avg_delay_s",
    "val_trip_delay_s",
    "val_queue_veh",
    "val_throughput_veh_h",
]
VALIDATION_TAGS = {
    "val_avg_delay_s": "validation/avg_delay_s",
    "val_trip_delay_s": "validation/trip_delay_s",
    "val_queue_veh": "validation/queue_veh",
    "val_throughput_veh_h": "validation/throughput_veh_h",
}
EPISODE_TAGS = {
    "mean_avg_delay_s": "episode/avg_delay_s",
    "mean_queue_veh": "episode/queue_veh",
    "mean_fuel_ml_s": "episode/fuel_ml_s",
    "throughput_veh_h": "episode/throughput_veh_h",
    "reward_sum": "episode/reward_sum",
    "dropped": "episode/dropped",
}

LEARNER_POINTS = {"loss": "losses/{}/loss", "td_error_abs": "losses/{}/td_error_abs", "q_mean": "charts/{}/q_mean", "epsilon": "charts/{}/epsilon", "per_beta": "charts/{}/per_beta"}
LEARNER_POINT_UPDATES = 10
"""Learning steps of one learner averaged into each of its TensorBoard points."""

PPO_LOSSES = ("loss", "policy_gradient_loss", "value_loss", "entropy_loss")
PPO_CHARTS = ("approx_kl", "clip_fraction", "explained_variance")


class RunLogger:
    """Writes a run's TensorBoard events under ``tb/`` and its ``episodes.csv``.

    Parameters
    ----------
    run_dir:
        The run folder.
    first_episode:
        Episodes before this one are kept in the CSV; later rows (written after the last
        checkpoint of a killed run) are dropped.
    purge_step:
        TensorBoard purges events after this global step when resuming.
    """

    def __init__(self, run_dir: Path, first_episode: int = 0, purge_step: int | None = None) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self.csv_path = Path(run_dir) / "episodes.csv"
        rows: list[dict[str, str]] = []
        if self.csv_path.is_file():
            with self.csv_path.open() as f:
                # a row cut short by a kill while it was appended lacks its last columns: dropped
                rows = [r for r in csv.DictReader(f) if None not in r.values() and r["episode"].isdigit() and int(r["episode"]) < first_episode]
        text = io.StringIO()
        writer = csv.DictWriter(text, fieldnames=EPISODE_COLUMNS, restval="", extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
        atomic_write_text(self.csv_path, text.getvalue())  # replaced in one step: a kill here loses no episode
        self.writer = SummaryWriter(log_dir=str(Path(run_dir) / "tb"), purge_step=purge_step)
        self._pending: dict[str, tuple[dict[str, float], int, int]] = {}  # agent -> (sums, updates, last step)

    def learner(self, agent: str, stats: dict[str, float], epsilon: float, step: int) -> None:
        """One learning step of ``agent`` at control step ``step``: summed into its next point."""
        values = {"loss": stats["loss"], "td_error_abs": stats["td_error_abs"], "q_mean": stats["q_mean"], "epsilon": epsilon}
        if not math.isnan(stats.get("per_beta", float("nan"))):
            values["per_beta"] = stats["per_beta"]
        sums, count, _ = self._pending.get(agent, ({}, 0, step))
        for key, value in values.items():
            sums[key] = sums.get(key, 0.0) + float(value)
        self._pending[agent] = (sums, count + 1, step)
        if count + 1 >= LEARNER_POINT_UPDATES:
            self._write_learner(agent)

    def _write_learner(self, agent: str) -> None:
        sums, count, step = self._pending.pop(agent)
        for key, total in sums.items():
            self.writer.add_scalar(LEARNER_POINTS[key].format(agent), total / count, step)

    def flush_learners(self) -> None:
        """Write every learner's partial point (at an episode's end, before its checkpoint)."""
        for agent in list(self._pending):
            self._write_learner(agent)

    def policy_update(self, agent: str, stats: dict[str, float], step: int) -> None:
        """One PPO update of ``agent`` (``stats``: the ``train/`` values SB3's ``PPO.train`` records)."""
        for key in PPO_LOSSES:
            if key in stats:
                self.writer.add_scalar(f"losses/{agent}/{key}", stats[key], step)
        for key in PPO_CHARTS:
            if key in stats:
                self.writer.add_scalar(f"charts/{agent}/{key}", stats[key], step)

    def episode(self, summary: dict[str, Any]) -> None:
        """The episode's ``episodes.csv`` row: written before its checkpoint (a resume drops the
        rows of episodes without one), with the learners' partial TensorBoard points."""
        self.flush_learners()
        with self.csv_path.open("a", newline="") as f:
            csv.DictWriter(f, fieldnames=EPISODE_COLUMNS).writerow({k: summary.get(k, "") for k in EPISODE_COLUMNS})

    def episode_scalars(self, summary: dict[str, Any]) -> None:
        """The episode's TensorBoard points: written after its checkpoint, so an episode a kill
        makes the run train again is not plotted twice (TensorBoard's purge on resume counts
        control steps, and these points are plotted by episode)."""
        for key, tag in EPISODE_TAGS.items():
            self.writer.add_scalar(tag, summary[key], summary["episode"])
        for key, tag in VALIDATION_TAGS.items():
            if key in summary:
                self.writer.add_scalar(tag, summary[key], summary["episode"])
        self.writer.flush()

    def close(self) -> None:
        self.flush_learners()
        self.writer.close()
