"""The traffic-signal environment: one PettingZoo agent per traffic light.

Data flow per control step: the agents' stage requests go through the timing rules
(:mod:`sb3_tsc.env.signals`), SUMO runs for one control step with yellow inserted where a light
switches, then :class:`~sb3_tsc.env.measurement.NetworkProbe` reads the sensors and the env turns
the reading into observations, rewards and network metrics.

The observation, the reward and the action set are named parts the env is handed through its
configuration (``EnvConfig.observation``, ``reward``, ``actions``): :mod:`~sb3_tsc.env.observations`,
:mod:`~sb3_tsc.env.rewards` and :mod:`~sb3_tsc.env.actions`; the thesis's are the defaults (11
values per agent on the grid, the differential waiting time, 2 stages).

Sensing, the zones' waiting and the turning counts live in :mod:`~sb3_tsc.env.measurement`,
:mod:`~sb3_tsc.env.zones` and :mod:`~sb3_tsc.env.turns`.
"""

from __future__ import annotations

import functools
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from sb3_tsc.env.actions import action_space, check_actions
from sb3_tsc.env.config import TRAINING_FUEL_INTERVAL_S, EnvConfig, check_arguments
from sb3_tsc.env.measurement import NetworkProbe, Snapshot
from sb3_tsc.env.network_metrics import NetworkMetrics
from sb3_tsc.env.observations import make_observation
from sb3_tsc.env.rewards import make_reward
from sb3_tsc.env.sensing import fit_detectors
from sb3_tsc.env.signals import StageTimer, check_whole_steps
from sb3_tsc.env.simulation import Simulation, episode_options
from sb3_tsc.env.stage_program import PROGRAM_ID as STAGE_PROGRAM_ID
from sb3_tsc.env.stage_program import light_clearance, stage_program, take_back, write_stage_programs
from sb3_tsc.env.topology import TrafficLightSpec, read_traffic_lights
from sb3_tsc.env.turns import TurnCounter
from sb3_tsc.env.zones import ZoneWaiting, zone_mean_waits
from sb3_tsc.errors import ConfigError, EpisodeError, SumoError


class TrafficSignalEnv(ParallelEnv):
    """PettingZoo ``ParallelEnv`` over a SUMO network; agent ids are traffic-light ids.

    Parameters
    ----------
    scenario:
        Where the SUMO inputs come from: anything with ``materialise(folder, episode_s)`` returning
        the SUMO input files, such as a ``GridScenario`` or a ``FileScenario``.
    config:
        Episode, timing and SUMO settings.
    work_dir:
        Folder for generated inputs and SUMO's trip output; a temporary folder by default.
    warmup_controller:
        Controller run during the warm-up (``reset(env)``, ``act(env)``); needed when
        ``config.warmup_s > 0``. :func:`sb3_tsc.runner.make_env` supplies the one
        ``config.warmup_controller`` names.
    render_mode:
        ``"human"`` shows the run in ``sumo-gui``.
    tripinfo:
        Write SUMO's trip output (needed for the trip-level delay; training can skip it).
    """

    metadata = {"name": "sb3_tsc_traffic_signals_v0", "render_modes": ["human"], "is_parallelizable": True}

    def __init__(
        self,
        scenario: Any,
        config: EnvConfig | None = None,
        work_dir: str | Path | None = None,
        warmup_controller: Any = None,
        render_mode: str | None = None,
        tripinfo: bool = True,
    ) -> None:
        super().__init__()
        self.config = config or EnvConfig()
        check_arguments(scenario, self.config, warmup_controller, render_mode)
        self.scenario = scenario
        self.render_mode = render_mode
        gui = self.config.gui or render_mode == "human"
        self._tmp = None
        if work_dir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="sb3_tsc_")
            work_dir = self._tmp.name
        self.work_dir = Path(work_dir)
        self.work_dir.mkdir(parents=True, exist_ok=True)
        self.inputs = self.scenario.materialise(self.work_dir, self.config.episode_s)
        self.lights: dict[str, TrafficLightSpec] = read_traffic_lights(self.inputs.net_file, self.config.program_id, self.config.detection_range_m)
        self.possible_agents = list(self.lights)
        self.agents: list[str] = []
        self.neighbours: dict[str, list[str]] = {a: list(s.neighbours) for a, s in self.lights.items()}
        self.sim = Simulation("traci" if gui else self.config.backend, gui=gui)
        self.tripinfo_file = self.work_dir / "tripinfo.xml.gz" if tripinfo else None  # SUMO compresses .gz itself
        # SUMO's own count of vehicles it gave up inserting, per second (read after the episode)
        self.sumo_summary_file = self.work_dir / "summary.xml.gz" if tripinfo else None
        self._index_sensors()
        self.probe.measure_entering, self.probe.fuel_interval_s = tripinfo, (None if tripinfo else TRAINING_FUEL_INTERVAL_S)  # for recorded episodes
        self.observation = make_observation(self.config.observation, self)
        self.reward = make_reward(self.config.reward, self)
        # imperfect detectors (None: the readings are the probe's, exactly)
        self.probe, self.detectors = fit_detectors(self.probe, self.config.sensing, self.observation.needs_speeds)
        self._n_stages = {a: s.n_stages for a, s in self.lights.items()}
        self.controlled_edges = {e for s in self.lights.values() for e in s.incoming_edges}
        """Edges that enter a controlled light (their turning proportions are measured)."""
        self.clearance_s = {a: light_clearance(s, self.config.timing, self.config.clearance_from_program) for a, s in self.lights.items()}
        """Yellow and all-red seconds of each light's transitions."""
        # SUMO runs every switch's yellow and all-red itself, from the env's own program
        self._programs = {a: stage_program(s.stages, *self.clearance_s[a]) for a, s in self.lights.items()}
        self.load_additional_file(write_stage_programs(self._programs, self.work_dir / "stages.add.xml"))
        self.warmup_controller = warmup_controller
        self._rng = np.random.default_rng(self.config.seed)
        self._episode_seed: int | None = None
        self.begin_s = 0.0
        """Simulation time at which the episode started (the scenario's begin)."""
        self.timers: dict[str, StageTimer] = {}
        self.snapshot: Snapshot | None = None
        self.step_metrics: dict[str, float] = {}
        self.edge_queues: dict[str, float] = {}
        self._finished = False
        self._released = False

    def _index_sensors(self) -> None:
        """The probe over every lane entering or leaving a light, and index arrays into its readings."""
        self.probe = NetworkProbe.for_lights(self.lights, self.config.detection_range_m)
        idx, lanes = self.probe.index, self.probe.lanes
        self._agent_lane_idx = {a: np.array([idx[l] for l in s.incoming_lanes]) for a, s in self.lights.items()}
        self._edge_lane_idx = {
            e: np.array([idx[l] for l in s.edge_lanes[e]])
            for s in self.lights.values()
            for e in (*s.incoming_edges, *s.outgoing_edges)
        }
        self.zones = ZoneWaiting(self._agent_lane_idx)
        lane_edge = {l: e for e, ix in self._edge_lane_idx.items() for l in (lanes[i] for i in ix)}
        self.turns = TurnCounter(lanes, lane_edge, {m for s in self.lights.values() for m in s.movements})
        self._count_turns = False
        self.metrics = NetworkMetrics(self._agent_lane_idx, self._edge_lane_idx, len(lanes), self.config.fuel_density_g_per_l)

    # -- spaces -----------------------------------------------------------------------------------
    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        self._spec(agent)  # the one-line error for an unknown agent
        return self.observation.space(agent)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return action_space(self.config.actions, self._spec(agent))

    def _spec(self, agent: str) -> TrafficLightSpec:
        try:
            return self.lights[agent]
        except KeyError:
            raise ConfigError(f"unknown agent '{agent}'; agents are the traffic lights {self.possible_agents}") from None

    # -- episode ----------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """SUMO's simulation time (absolute: a scenario may begin at 7:00, 25200 s)."""
        return self.snapshot.time_s if self.snapshot is not None else 0.0

    @property
    def elapsed_s(self) -> float:
        """Simulated seconds since the episode began; warm-up and episode length count from here."""
        return self.time_s - self.begin_s

    @property
    def episode_seed(self) -> int | None:
        """SUMO seed of the current episode."""
        return self._episode_seed

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._episode_seed = int(self._rng.integers(0, 2**31 - 1))
        api = self.sim.start(self.sumo_command_args(self._episode_seed, self._episode_inputs(self._episode_seed)))
        self.begin_s = float(api.simulation.getTime())
        check_whole_steps(self.config.timing, float(api.simulation.getDeltaT()), self.clearance_s)
        self.probe.attach(api)
        self.timers = {a: StageTimer(s.n_stages, self.config.timing) for a, s in self.lights.items()}
        for a in self.lights:
            api.trafficlight.setProgram(a, STAGE_PROGRAM_ID)
            api.trafficlight.setPhase(a, 0)  # the first stage
        self.turns.reset()
        self._count_turns = False
        self.zones.reset()
        self._finished = False
        self._released = False
        self.agents = list(self.possible_agents)
        self._read()
        if self.warmup_controller is not None:
            self.warmup_controller.reset(self)
        while self.elapsed_s + 1e-9 < self.config.warmup_s:
            self._advance(self.warmup_controller.act(self))
            self._read()
        if self._released:  # SUMO ran the network's program through the warm-up: the agents take over
            self.timers, self._released = take_back(api, self.lights, self.config.timing), False
        self._count_turns = False  # until a controller asks for them (count_turns)
        self.reward.reset(self)
        obs = self._observe_all()
        infos = {a: self._info(a, 0.0) for a in self.agents}
        return obs, infos

    def step(self, actions: dict[str, Any]):
        if self._finished or not self.agents:
            raise EpisodeError("the episode has ended (or never started); call reset() before step()")
        requests = check_actions(actions, self._n_stages, self.agents, self._released, self.action_space, self._spec)
        had_choice = {a: t.has_choice for a, t in self.timers.items()}
        self._advance(requests)
        self._read()
        rewards = self.reward.rewards(self)
        obs = self._observe_all()
        infos = {a: self._info(a, rewards[a]) for a in self.agents}
        for a, info in infos.items():
            info["had_choice"] = had_choice[a]
        done = self.elapsed_s + 1e-9 >= self.config.episode_s
        terminations = {a: False for a in self.agents}
        truncations = {a: done for a in self.agents}
        if done:
            self._finished = True
            self.agents = []
            for info in infos.values():
                # read by SuperSuit/SB3 vector wrappers: a time limit, to bootstrap from
                info["TimeLimit.truncated"] = True
        return obs, rewards, terminations, truncations, infos

    def close(self) -> None:
        self.sim.close()
        self._finished = True
        self.agents = []

    def render(self) -> None:
        """The GUI renders itself when ``render_mode='human'``; nothing to return."""
        return None

    # -- helpers ----------------------------------------------------------------------------------
    def _episode_inputs(self, seed: int) -> Any:
        """The SUMO inputs of the episode with seed ``seed``: the scenario's, or, when the scenario
        draws its reality per episode (domain randomisation), that episode's route files."""
        if getattr(self.scenario, "randomise", None) is None:
            return self.inputs
        drawn = self.scenario.for_episode(seed).materialise(self.work_dir / "episode", self.config.episode_s)
        # the same network and the env's own programs; only the demand and drivers are drawn
        return replace(drawn, net_file=self.inputs.net_file, additional_files=list(self.inputs.additional_files))

    def sumo_command_args(self, seed: int, inputs: Any = None) -> list[str]:
        """SUMO's command line (without the binary) for an episode with SUMO seed ``seed``
        (``inputs``: other SUMO inputs than the scenario's own)."""
        files = self.tripinfo_file, self.sumo_summary_file
        return (inputs or self.inputs).command_args() + episode_options(self.config, seed, *files, gui=self.sim.gui)

    def load_additional_file(self, path: str | Path) -> None:
        """Have SUMO load ``path`` (an additional file, e.g. signal programs) from the next
        ``reset`` on, beside the scenario's own additional files."""
        path = Path(path)
        if path not in self.inputs.additional_files:
            self.inputs.additional_files.append(path)

    def release_signals(self) -> None:
        """Let SUMO run the lights' programs for the rest of the episode: from now on the env
        only measures (stage requests are ignored); the next ``reset`` takes the lights back."""
        self._released = True

    def _run_to(self, time_s: float) -> None:
        """Run SUMO up to ``time_s``; SUMO's own error becomes a one-line :class:`SumoError`."""
        try:
            self.sim.api.simulationStep(time_s)
        except Exception as exc:  # libsumo's TraCIException, TraCI's FatalTraCIError
            message = " ".join(str(exc).split()) or type(exc).__name__
            raise SumoError(f"SUMO stopped before {time_s:g} s: {message}; check the scenario's files and the disk") from None

    def _advance(self, requests: dict[str, int]) -> None:
        """Apply the timing rules and run SUMO for one control step."""
        api = self.sim.api
        timing = self.config.timing
        t0 = api.simulation.getTime()
        if self._released:
            self._run_to(t0 + timing.control_step_s)
            return
        set_phase = api.trafficlight.setPhase
        for agent, timer in self.timers.items():
            target = timer.decide(requests.get(agent, timer.stage))
            if target != timer.stage:
                # its yellow, then its all-red, then the new green, each for its clearance time
                set_phase(agent, self._programs[agent].switch_phase[(timer.stage, target)])
            timer.commit(target, timing.control_step_s)
        self._run_to(t0 + timing.control_step_s)

    def _read(self) -> None:
        snap = truth = self.probe.read()
        if self.detectors is not None:
            # observations, rewards and controllers get what the detectors report
            snap = self.detectors.sense(truth, self._episode_seed)
        self.snapshot = snap
        delays = self.zones.update(snap.lane_ids, snap.accumulated_wait_s)
        if snap is not truth:  # while the metrics stay what is on the lanes
            delays = zone_mean_waits(self._agent_lane_idx, truth.lane_ids, truth.accumulated_wait_s)
        # edge queues and measured turning movements (for Max Pressure)
        self.edge_queues = self.metrics.edge_queues(snap)
        if self._count_turns:
            self.turns.update(snap.lane_ids, snap.accumulated_wait_s)
        self.step_metrics = self.metrics.step_metrics(truth, delays)

    def count_turns(self) -> None:
        """Count turning movements from now until the episode ends (Max Pressure reads them). The
        warm-up counts them when its controller asks; afterwards, counting stops until asked."""
        self._count_turns = True

    def turn_proportions(self, edge: str) -> dict[str, float]:
        """Measured share of vehicles leaving ``edge`` towards each downstream edge (this step)."""
        return self.turns.shares.get(edge, {})

    def _observe_all(self) -> dict[str, np.ndarray]:
        """Every live agent's observation (``config.observation``)."""
        return self.observation.observe(self)

    def _info(self, agent: str, reward: float) -> dict[str, Any]:
        timer = self.timers[agent]
        return {
            "local_reward": reward,
            "zone_waiting_s": self.zones.wait_s[agent],
            "queue_veh": self.step_metrics.get(f"{agent}_queue_veh", 0.0),
            "stage": timer.stage,
            "elapsed_s": timer.elapsed_s,
            "can_switch": timer.can_switch,
            "decision": timer.has_choice,  # the request for the next step decides it
            "time_s": self.time_s,
        }
