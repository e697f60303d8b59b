"""The lockstep loop, whatever the learners: rounds of K episodes, one per simulation.

Read top to bottom:

    for each round of K episodes (K simulations, in worker processes when pipelined):
        reset the simulations (Max Pressure warm-up inside, nothing stored)
        every control step:
            the learners' side chooses every simulation's actions
            the simulations advance 5 s; the side stores each step and learns on its schedule
        the side logs the episodes, validates if due and checkpoints (:func:`close_round`)

The side is the algorithm's part (:class:`~sb3_tsc.runner.lockstep.Lockstep` for DQN,
:class:`~sb3_tsc.runner.policy_gradient.PolicyGradient` for PPO): ``choose(observations)``,
``observe(obs, actions, steps)``, ``exploration_rate`` (a callable, or None without epsilon),
``pipelined`` and ``end_episodes(sims, steps, episodes_done, wall_s, echo)``. With a pipelined
side (and ``TrainConfig.pipelined``), the simulations run in worker processes (one or K): as soon
as they return a step the next actions are chosen and sent, and the side stores and learns from
the step while the workers simulate the next one.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable

from sb3_tsc.errors import ConfigError
from sb3_tsc.runner.checkpoint import save_checkpoint
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.context import TrainingRun
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.logging import RunLogger
from sb3_tsc.runner.progress import EpisodeBar, episode_line
from sb3_tsc.runner.simulations import InProcessSimulation, SimStep
from sb3_tsc.runner.workers import WorkerSimulations

Builder = Callable[[dict], tuple[dict[str, Any], int]]
"""Agent spaces -> (learners, control steps done so far)."""
SideMaker = Callable[[TrainingRun, dict[str, Any], RunLogger, int, list[str]], Any]
"""(run, learners, logger, control steps done, agents) -> the learners' side of the loop."""


def open_simulations(config: TrainConfig, run_dir: Path, scenario: Any, factory: EnvFactory, overlap: bool):
    """K worker processes, or with K = 1 and no ``overlap`` one simulation in this process."""
    if config.sim_workers == 1 and not overlap:
        return InProcessSimulation(config, run_dir, scenario, factory)
    return WorkerSimulations(config, run_dir, config.sim_workers, scenario, factory)


def close_round(
    loop: Any, sims: Any, summaries: list[dict[str, Any]], models: dict[str, Any], state: dict[str, Any], episodes_done: int, echo: bool, save_buffers: bool = False
) -> None:
    """The end of a round of episodes: validate if due, write the episodes' rows, checkpoint
    (``state`` plus the best validation), then their TensorBoard points, keep the best learners,
    and print the episode lines.

    Parameters
    ----------
    loop:
        The learners' side of the loop (its ``config``, ``run_dir``, ``logger`` and ``validator``).
    sims:
        The simulations (released for a validation).
    summaries:
        One summary per finished episode (a validation joins the last).
    models, state:
        What the checkpoint holds.
    episodes_done:
        Episodes finished with this round.
    save_buffers:
        Also checkpoint the learners' replay buffers.
    """
    best = False
    if loop.validator.due(episodes_done, len(summaries)):
        sims.release()
        validation = loop.validator.run(models, episodes_done)
        summaries[-1].update(validation)
        best = loop.validator.record(validation, episodes_done)
    for summary in summaries:
        loop.logger.episode(summary)
    saved = save_checkpoint(loop.run_dir, episodes_done, models, {**state, "best_validation": loop.validator.best}, save_buffers=save_buffers)
    for summary in summaries:
        loop.logger.episode_scalars(summary)
    if best:
        loop.validator.keep_best(saved)
    if echo:
        for summary in summaries:
            print(episode_line(summary, loop.config, saved), flush=True)


def run_round(sims: Any, side: Any, episodes: list[int], bar: EpisodeBar, pipelined: bool) -> list[SimStep]:
    """Simulate episodes ``episodes`` (one per simulation) to their end; return the last steps
    (``pipelined``: choose the next actions before the side observes a step)."""
    obs = sims.reset(episodes)
    actions = side.choose(obs)
    sims.step_async(actions)
    while True:
        steps = sims.step_wait()
        next_obs = [s.observations for s in steps]
        ended = steps[0].summary is not None
        if pipelined and not ended:
            next_actions = side.choose(next_obs)
            sims.step_async(next_actions)  # the workers simulate while the learners learn
        side.observe(obs, actions, steps)
        bar.update(steps[0], side.exploration_rate)
        if ended:
            return steps
        if not pipelined:
            next_actions = side.choose(next_obs)
            sims.step_async(next_actions)
        obs, actions = next_obs, next_actions


def train_rounds(run: TrainingRun, build: Builder, make_side: SideMaker) -> list[dict[str, Any]]:
    """Train the learners ``build`` makes (fresh, or those of the run's checkpoint) from the
    run's next episode, round after round, through the side ``make_side`` makes."""
    config = run.config
    k_sims = config.sim_workers
    if run.first_episode % k_sims:
        raise ConfigError(f"the checkpoint is at episode {run.first_episode}, not a multiple of sim_workers={k_sims}")
    pipelined = config.pipelined and getattr(make_side, "pipelined", False)
    sims = open_simulations(config, run.run_dir, run.scenario, run.factory, overlap=pipelined)
    summaries: list[dict[str, Any]] = []
    logger = None
    try:
        spaces = sims.spaces()
        learners, global_step = build(spaces)
        logger = RunLogger(run.run_dir, run.first_episode, purge_step=run.purge_step)
        side = make_side(run, learners, logger, global_step, list(spaces))
        for first in range(run.first_episode, config.episodes, k_sims):
            started = time.perf_counter()
            with EpisodeBar(run.progress, config, first, workers=k_sims) as bar:
                steps = run_round(sims, side, list(range(first, first + k_sims)), bar, pipelined and sims.overlaps)
            summaries += side.end_episodes(sims, steps, first + k_sims, time.perf_counter() - started, run.echo)
    finally:
        if logger is not None:
            logger.close()
        sims.close()
    return summaries
