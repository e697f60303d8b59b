"""Training: 16 learners in lockstep on one SUMO simulation (or one shared learner).

Independent learners (the thesis) -- read top to bottom:

    for each episode:
        reset the env (Max Pressure warm-up inside, nothing stored)
        every control step:
            each agent acts epsilon-greedily on its own (scheme-shaped) observation, dropout off
              (all agents' Q-networks evaluated in one batch)
            the env advances 5 s; each transition goes into its own agent's buffer
            each learner learns / syncs its target on its own schedule
        log the episode, checkpoint everything atomically

Shared learner (parameter sharing, thesis 3.3): the same env stack, padded to equal observation
sizes (and optionally tagged with a one-hot agent id) by SuperSuit, vectorised into an SB3 VecEnv
with one sub-env per agent and trained by SB3's own ``learn`` loop.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from sb3_tsc.env import TrafficSignalEnv
from sb3_tsc.errors import ConfigError
from sb3_tsc.learners import PrioritizedDQN, make_learner
from sb3_tsc.learners.batched import BatchedGreedy
from sb3_tsc.metrics import write_json
from sb3_tsc.runner.checkpoint import (
    folder_size_bytes,
    latest_checkpoint,
    load_learners,
    load_runner_state,
    restore_random_states,
    save_checkpoint,
)
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.logging import RunLogger
from sb3_tsc.runner.monitor import EpisodeMonitor
from sb3_tsc.scenario import GridScenario, GridSpec, schedule_by_name
from wrappers import ScaledRewards, apply_scheme

SHARED = "shared"


def make_training_env(config: TrainConfig, run_dir: Path, demand: str, tripinfo: bool = False, scenario: Any = None):
    """The base env (on ``scenario``, default the built-in grid with ``demand``) and the scheme wrapper on top."""
    if scenario is None:
        scenario = GridScenario(spec=GridSpec(rows=config.rows, cols=config.cols), demand=schedule_by_name(demand))
    base = TrafficSignalEnv(scenario, config.env, work_dir=Path(run_dir) / "sumo", tripinfo=tripinfo)
    return base, apply_scheme(base, config.scheme, config.self_weight)


def _scaled(env, config: TrainConfig):
    """Reward scaling for the learners, above the monitor so logged reward sums stay unscaled."""
    return ScaledRewards(env, config.reward_scale) if config.reward_scale != 1.0 else env


def learner_seed(seed: int, index: int) -> int:
    return int(np.random.SeedSequence([int(seed), 7919, index]).generate_state(1)[0] % (2**31 - 1))


def _prepare(run_dir: Path, config: TrainConfig | None, resume: bool) -> tuple[TrainConfig, dict[str, Any] | None, Path | None]:
    if resume:
        checkpoint = latest_checkpoint(run_dir)
        if checkpoint is None:
            raise ConfigError(f"'{run_dir}' has no checkpoint to resume; train into it first (without --resume)")
        state = load_runner_state(checkpoint)
        saved = TrainConfig.from_dict(state["config"])
        if config is not None and config.episodes != saved.episodes:
            saved = saved.with_overrides(episodes=config.episodes)  # resuming may extend a run
        return saved, state, checkpoint
    if config is None:
        raise ConfigError("no training configuration given")
    if latest_checkpoint(run_dir) is not None:
        raise ConfigError(f"'{run_dir}' already holds a training run; pass --resume to continue it or choose another --out")
    run_dir.mkdir(parents=True, exist_ok=True)
    return config, None, None


def train(
    config: TrainConfig | None,
    run_dir: str | Path,
    resume: bool = False,
    progress: bool = True,
    echo: bool = True,
    scenario: Any = None,
) -> list[dict[str, Any]]:
    """Train (or resume) a run in ``run_dir``; return the summaries of the episodes trained now.

    Parameters
    ----------
    config:
        The run's configuration (ignored when resuming, except a larger ``episodes``).
    run_dir:
        Run folder: ``config.json``, ``episodes.csv``, ``tb/``, ``checkpoints/``, ``sumo/``.
    resume:
        Continue from the last complete episode of ``run_dir``.
    progress:
        Show a progress bar per episode.
    echo:
        Print one line per finished episode.
    scenario:
        Train on this scenario (e.g. a ``FileScenario`` of your own network) instead of the
        built-in grid with ``config.train_demand``. It is not stored in the checkpoint: pass it
        again when resuming.
    """
    run_dir = Path(run_dir)
    config, state, checkpoint = _prepare(run_dir, config, resume)
    th.set_num_threads(config.torch_threads)
    write_json(run_dir / "config.json", {"train": config.to_dict(), "planned_learning_steps": config.planned_learning_steps})
    if config.learners == SHARED:
        return _train_shared(config, run_dir, state, checkpoint, progress, echo, scenario)
    return _train_independent(config, run_dir, state, checkpoint, progress, echo, scenario)


def _episode_line(summary: dict[str, Any], episodes: int) -> str:
    return (
        f"episode {summary['episode'] + 1}/{episodes}: avg delay {summary['mean_avg_delay_s']:.1f} s, "
        f"queue {summary['mean_queue_veh']:.1f} veh, fuel {summary['mean_fuel_ml_s']:.1f} ml/s, "
        f"throughput {summary['throughput_veh_h']:.0f} veh/h, reward {summary['reward_sum']:.0f}, "
        f"epsilon {summary['epsilon']:.3f}, {summary['wall_s']:.0f} s"
    )


def _independent_learners(config, spaces, state, checkpoint) -> tuple[dict[str, PrioritizedDQN], int]:
    """Fresh learners, or those of ``checkpoint``; and the control steps done so far."""
    if checkpoint is not None:
        learners = load_learners(checkpoint, spaces, load_buffers=True)
        restore_random_states(state["random"])
        global_step = state["global_step"]
    else:
        learners = {
            a: make_learner(*spaces[a], config.learner, learner_seed(config.seed, k), config.planned_learning_steps)
            for k, a in enumerate(spaces)
        }
        global_step = 0
    for learner in learners.values():
        learner.use_streams(config.sim_workers)
    return learners, global_step


def _observe_step(learners, logger, global_step, obs, actions, rewards, next_obs, truncations, terminations, stream=0) -> None:
    """Hand every agent its transition (agent order: the learners'); log each learning step."""
    for a, learner in learners.items():
        before = learner.learning_steps
        learner.observe(obs[a], actions[a], rewards[a], next_obs[a], truncations[a], terminations[a], stream=stream)
        if learner.learning_steps != before:
            logger.learner(a, learner.stats, learner.exploration_rate, global_step)


def _end_episode(learners, logger, monitor_summary, global_step, wall_s) -> dict[str, Any]:
    """Advance every learner's episode clock; log and return the episode's summary."""
    for learner in learners.values():
        learner.on_episode_end()
    summary = dict(monitor_summary)
    summary.update(epsilon=float(np.mean([m.exploration_rate for m in learners.values()])), global_step=global_step, wall_s=wall_s)
    logger.episode(summary)
    return summary


def _save_independent(run_dir, episodes_done, learners, global_step, config, agents) -> Path:
    return save_checkpoint(
        run_dir,
        episodes_done,
        learners,
        {"global_step": global_step, "config": config.to_dict(), "mode": "independent", "agents": agents},
        save_buffers=config.save_replay_buffers,
    )


def _train_independent(config, run_dir, state, checkpoint, progress, echo, scenario=None) -> list[dict[str, Any]]:
    if config.sim_workers > 1:
        return _train_independent_workers(config, run_dir, state, checkpoint, progress, echo, scenario)
    base, scheme_env = make_training_env(config, run_dir, config.train_demand, scenario=scenario)
    first_episode = state["episodes_done"] if state else 0
    env = _scaled(EpisodeMonitor(scheme_env, config.seed, first_episode), config)
    agents = list(base.possible_agents)
    spaces = {a: (env.observation_space(a), env.action_space(a)) for a in agents}
    learners, global_step = _independent_learners(config, spaces, state, checkpoint)
    acting = BatchedGreedy(learners)
    logger = RunLogger(run_dir, first_episode, purge_step=global_step if checkpoint is not None else None)
    summaries = []
    try:
        for episode in range(first_episode, config.episodes):
            started = time.perf_counter()
            obs, _infos = env.reset()
            bar = _progress_bar(progress, config, episode, base.time_s)
            while base.agents:
                actions = acting.epsilon_greedy(obs)
                next_obs, rewards, terminations, truncations, _infos = env.step(actions)
                global_step += 1
                _observe_step(learners, logger, global_step, obs, actions, rewards, next_obs, truncations, terminations)
                obs = next_obs
                _advance_bar(bar, base, learners)
            if bar is not None:
                bar.close()
            summary = _end_episode(learners, logger, find_wrapper(env, EpisodeMonitor).last_summary, global_step, time.perf_counter() - started)
            saved = _save_independent(run_dir, episode + 1, learners, global_step, config, agents)
            summaries.append(summary)
            if echo:
                print(_episode_line(summary, config.episodes) + _size_note(config, saved), flush=True)
    finally:
        logger.close()
        env.close()
    return summaries


def _train_independent_workers(config, run_dir, state, checkpoint, progress, echo, scenario=None) -> list[dict[str, Any]]:
    """K simulation workers run K episodes at a time; the learners stay in this process.

    Same loop as with one simulation, pipelined: as soon as the workers return a step, the next
    actions are chosen and sent, and the learners store and learn from the step while the
    workers simulate the next one (actions therefore come from the policy one learning update
    behind). Transitions are stored worker by worker, each in that worker's replay stream.
    """
    from sb3_tsc.runner.workers import SimulationWorkers

    base, scheme_env = make_training_env(config, run_dir, config.train_demand, scenario=scenario)  # spaces only: no SUMO is started
    env = _scaled(scheme_env, config)
    agents = list(base.possible_agents)
    spaces = {a: (env.observation_space(a), env.action_space(a)) for a in agents}
    env.close()
    k_workers = config.sim_workers
    first_episode = state["episodes_done"] if state else 0
    if first_episode % k_workers:
        raise ConfigError(f"the checkpoint is at episode {first_episode}, not a multiple of sim_workers={k_workers}")
    learners, global_step = _independent_learners(config, spaces, state, checkpoint)
    logger = RunLogger(run_dir, first_episode, purge_step=global_step if checkpoint is not None else None)
    workers = SimulationWorkers(config, run_dir, k_workers, scenario)
    summaries = []
    acting = BatchedGreedy(learners)

    def choose(observations: list[dict[str, np.ndarray]]) -> list[dict[str, int]]:
        return [acting.epsilon_greedy(obs) for obs in observations]

    try:
        for first in range(first_episode, config.episodes, k_workers):
            started = time.perf_counter()
            obs = workers.reset(list(range(first, first + k_workers)))
            bar = _progress_bar(progress, config, first, config.env.warmup_s)
            actions = choose(obs)
            workers.step_async(actions)
            while True:
                steps = workers.step_wait()
                next_obs = [s.observations for s in steps]
                ended = steps[0].summary is not None
                if not ended:
                    next_actions = choose(next_obs)
                    workers.step_async(next_actions)  # the workers simulate while the learners learn
                for k, step in enumerate(steps):
                    global_step += 1
                    _observe_step(learners, logger, global_step, obs[k], actions[k], step.rewards, next_obs[k], step.truncations, step.terminations, stream=k)
                if bar is not None:
                    bar.n = steps[0].time_s
                    bar.set_postfix(workers=k_workers, delay=f"{steps[0].avg_delay_s:.0f}s", refresh=False)
                    bar.refresh()
                if ended:
                    break
                obs, actions = next_obs, next_actions
            if bar is not None:
                bar.close()
            wall = time.perf_counter() - started
            summaries += [_end_episode(learners, logger, step.summary, global_step, wall) for step in steps]
            saved = _save_independent(run_dir, first + k_workers, learners, global_step, config, agents)
            if echo:
                for summary in summaries[-k_workers:]:
                    print(_episode_line(summary, config.episodes) + _size_note(config, saved), flush=True)
    finally:
        workers.close()
        logger.close()
    return summaries


def _size_note(config: TrainConfig, checkpoint: Path) -> str:
    if not config.save_replay_buffers:
        return ""
    return f", checkpoint with replay buffers {folder_size_bytes(checkpoint) / 1e6:.0f} MB"


def _progress_bar(progress: bool, config: TrainConfig, episode: int, start_s: float):
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(
        total=config.env.episode_s,
        initial=start_s,
        unit="sim s",
        desc=f"episode {episode + 1}/{config.episodes}",
        leave=False,
    )


def _advance_bar(bar, base: TrafficSignalEnv, learners: dict[str, PrioritizedDQN]) -> None:
    if bar is None:
        return
    bar.n = base.time_s
    if int(base.time_s) % 100 == 0:
        eps = np.mean([m.exploration_rate for m in learners.values()])
        bar.set_postfix(eps=f"{eps:.3f}", delay=f"{base.step_metrics['avg_delay_s']:.0f}s")
    bar.refresh()


# -- parameter sharing -------------------------------------------------------------------------------


def shared_env_stack(monitor, agent_id_feature: bool):
    """SuperSuit: pad every agent to the largest observation, optionally tag the agent id."""
    import supersuit

    env = supersuit.pad_observations_v0(monitor)
    if agent_id_feature:
        env = supersuit.agent_indicator_v0(env, type_only=False)
    return env


def find_wrapper(env: Any, cls: type) -> Any:
    """The first wrapper of type ``cls`` inside a stack of SB3, SuperSuit and PettingZoo wrappers."""
    seen = 0
    while env is not None and seen < 64:
        if isinstance(env, cls):
            return env
        if hasattr(env, "vec_envs"):
            env = env.vec_envs[0]
        else:
            env = next((getattr(env, name) for name in ("venv", "par_env", "aec_env", "env") if getattr(env, name, None) is not None), None)
        seen += 1
    raise LookupError(f"no {cls.__name__} in the env stack")


def _train_shared(config, run_dir, state, checkpoint, progress, echo, scenario=None) -> list[dict[str, Any]]:
    import supersuit
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.utils import set_random_seed

    _base, scheme_env = make_training_env(config, run_dir, config.train_demand, scenario=scenario)
    first_episode = state["episodes_done"] if state else 0
    finished: list[dict[str, Any]] = []
    par_env = shared_env_stack(_scaled(EpisodeMonitor(scheme_env, config.seed, first_episode), config), config.agent_id_feature)
    vec = supersuit.pettingzoo_env_to_vec_env_v1(par_env)
    vec = supersuit.concat_vec_envs_v1(vec, 1, num_cpus=0, base_class="stable_baselines3")
    # concat_vec_envs_v1 steps a pickled copy of the stack: find the monitor that actually runs
    monitor = find_wrapper(vec, EpisodeMonitor)
    monitor.on_episode_end = finished.append
    base = monitor.unwrapped
    n_agents = len(base.possible_agents)
    steps_per_episode = config.control_steps_per_episode
    lc = config.learner
    # SB3 counts transitions (n_agents per control step) for these two; keep them in control steps
    sb3_overrides = {
        "target_update_interval": lc.target_update_interval * n_agents,
        "learning_starts": lc.learning_starts * n_agents,
    }
    if checkpoint is not None:
        model = PrioritizedDQN.load(Path(checkpoint) / "learners" / f"{SHARED}.zip", env=vec, device="cpu")
        buffer = Path(checkpoint) / "buffers" / f"{SHARED}.pkl"
        if buffer.is_file():
            model.load_replay_buffer(buffer)
        if SHARED in state.get("action_space_rng", {}):
            model.action_space.np_random.bit_generator.state = state["action_space_rng"][SHARED]
        restore_random_states(state["random"])
        global_step = state["global_step"]
    else:
        seed = learner_seed(config.seed, 0)
        # SuperSuit's vector env has no seed(): seed SB3's generators here, episodes seed the env
        set_random_seed(seed)
        model = PrioritizedDQN(
            "MlpPolicy",
            vec,
            learner=lc,
            shared_buffer=True,
            seed=None,
            beta_anneal_steps=config.planned_learning_steps,
            **sb3_overrides,
        )
        model.per_rng = np.random.default_rng(seed)
        model.action_space.seed(seed)
        global_step = 0
    model.set_logger(Logger(folder=None, output_formats=[]))
    logger = RunLogger(run_dir, first_episode, purge_step=global_step if checkpoint is not None else None)
    summaries: list[dict[str, Any]] = []
    clock = {"global_step": global_step, "learning_steps": model.learning_steps, "started": time.perf_counter()}

    def after_control_step() -> None:
        clock["global_step"] += 1
        if model.learning_steps != clock["learning_steps"]:
            clock["learning_steps"] = model.learning_steps
            logger.learner(SHARED, model.stats, model.exploration_rate, clock["global_step"])
        while finished:
            summary = finished.pop(0)
            model.on_episode_end()
            summary.update(epsilon=model.exploration_rate, global_step=clock["global_step"], wall_s=time.perf_counter() - clock["started"])
            clock["started"] = time.perf_counter()
            logger.episode(summary)
            saved = save_checkpoint(
                run_dir,
                summary["episode"] + 1,
                {SHARED: model},
                {"global_step": clock["global_step"], "config": config.to_dict(), "mode": SHARED, "agents": list(base.possible_agents)},
                save_buffers=config.save_replay_buffers,
            )
            summaries.append(summary)
            if echo:
                print(_episode_line(summary, config.episodes) + _size_note(config, saved), flush=True)

    class _Stop(BaseCallback):
        def _on_step(self) -> bool:
            return monitor.episode < config.episodes or bool(finished)

    model.step_hook = after_control_step
    remaining = (config.episodes - first_episode) * steps_per_episode * n_agents
    try:
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=_Stop(), reset_num_timesteps=checkpoint is None, progress_bar=progress)
    finally:
        model.step_hook = None
        logger.close()
        vec.close()
    return summaries
