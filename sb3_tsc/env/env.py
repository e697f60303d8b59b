"""The traffic-signal environment: one PettingZoo agent per traffic light.

Data flow per control step: the agents' stage requests go through the timing rules
(:mod:`sb3_tsc.env.signals`), SUMO runs for one control step with yellow inserted where a light
switches, then :class:`~sb3_tsc.env.measurement.NetworkProbe` reads the sensors and the env turns
the reading into observations, rewards and network metrics.

The observation, the reward and the action set are named parts the env is handed through its
configuration (``EnvConfig.observation``, ``reward``, ``actions``): :mod:`~sb3_tsc.env.observations`,
:mod:`~sb3_tsc.env.rewards` and :mod:`~sb3_tsc.env.actions`; the thesis's are the defaults (11
values per agent on the grid, the differential waiting time, 2 stages).

(About 330 lines: the ParallelEnv contract in one class. Sensing, the zones' waiting and the
turning counts live in :mod:`~sb3_tsc.env.measurement`, :mod:`~sb3_tsc.env.zones` and
:mod:`~sb3_tsc.env.turns`.)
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

from sb3_tsc.env.actions import action_space
from sb3_tsc.env.config import EnvConfig
from sb3_tsc.env.measurement import NetworkProbe, Snapshot
from sb3_tsc.env.observations import make_observation
from sb3_tsc.env.rewards import make_reward
from sb3_tsc.env.sensing import SpeedProbe, fit_detectors
from sb3_tsc.env.signals import StageTimer, check_whole_steps
from sb3_tsc.env.simulation import Simulation
from sb3_tsc.env.stage_program import PROGRAM_ID as STAGE_PROGRAM_ID
from sb3_tsc.env.stage_program import stage_program, write_stage_programs
from sb3_tsc.env.topology import TrafficLightSpec, read_traffic_lights
from sb3_tsc.env.turns import TurnCounter
from sb3_tsc.env.zones import ZoneWaiting, zone_mean_waits
from sb3_tsc.errors import ConfigError, EpisodeError, SumoError


def check_arguments(scenario: Any, config: EnvConfig, warmup_controller: Any, render_mode: str | None) -> None:
    """One-line errors for an env that could not run as asked."""
    if scenario is None:
        raise ConfigError("no scenario given; pass a GridScenario or FileScenario from sb3_tsc.scenario")
    if warmup_controller is None and config.warmup_s > 0:
        raise ConfigError(
            f"warmup_s={config.warmup_s:g} needs a warmup_controller; pass one (e.g. "
            "sb3_tsc.controllers.MaxPressure()), set warmup_s=0, or build the env with sb3_tsc.runner.make_env"
        )
    if render_mode not in (None, "human"):
        raise ConfigError(f"render_mode '{render_mode}' is not supported; use None or 'human' (sumo-gui)")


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
        ``config.warmup_s > 0``. :func:`sb3_tsc.runner.make_env` supplies Max Pressure.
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
        # imperfect detectors (None: the readings are the probe's, exactly)
        self.probe, self.detectors = fit_detectors(self.probe, self.config.sensing)
        self.observation = make_observation(self.config.observation, self)
        if self.observation.needs_speeds:
            if self.detectors is not None:
                raise ConfigError(f"observation '{self.config.observation}' reads vehicle speeds, which the imperfect detectors do not report; choose observation 'thesis' or 'pressure' with sensing")
            self.probe = SpeedProbe(self.probe)
        self.reward = make_reward(self.config.reward, self)
        self._n_stages = {a: s.n_stages for a, s in self.lights.items()}
        self.controlled_edges = {e for s in self.lights.values() for e in s.incoming_edges}
        """Edges that enter a controlled light (their turning proportions are measured)."""
        self.clearance_s = {a: self._light_clearance(s) for a, s in self.lights.items()}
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
        lanes: list[str] = []
        lengths: dict[str, float] = {}
        for spec in self.lights.values():
            for edge in (*spec.incoming_edges, *spec.outgoing_edges):
                for lane in spec.edge_lanes[edge]:
                    if lane not in lengths:
                        lanes.append(lane)
                        lengths[lane] = spec.lane_lengths_m[lane]
        upstream = {lane: segs for s in self.lights.values() for lane, segs in s.upstream.items()}
        self.probe = NetworkProbe(lanes, lengths, self.config.detection_range_m, upstream)
        idx = self.probe.index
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
        # sums over lanes as one matrix product per reading (0/1 weights on integer counts: exact)
        agents = list(self.lights)
        self._agent_sum = np.zeros((len(agents), len(lanes)))
        for row, a in enumerate(agents):
            self._agent_sum[row, self._agent_lane_idx[a]] = 1.0
        self._edge_names = list(self._edge_lane_idx)
        self._edge_sum = np.zeros((len(self._edge_names), len(lanes)))
        for row, e in enumerate(self._edge_names):
            self._edge_sum[row, self._edge_lane_idx[e]] = 1.0
        self._metric_keys = [(f"{a}_delay_s", f"{a}_queue_veh") for a in agents]

    def _light_clearance(self, spec: TrafficLightSpec) -> tuple[float, float]:
        timing = self.config.timing
        if self.config.clearance_from_program and spec.program_yellow_s is not None:
            yellow, all_red = spec.program_yellow_s, spec.program_all_red_s
        else:
            yellow, all_red = timing.yellow_s, timing.all_red_s
        if yellow + all_red >= timing.control_step_s:
            raise ConfigError(
                f"traffic light '{spec.id}' has {yellow:g} s yellow and {all_red:g} s all-red in its program, no shorter than "
                f"the {timing.control_step_s:g} s control step; lengthen control_step_s or set clearance_from_program = false"
            )
        return yellow, all_red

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
        self._count_turns = False  # until a controller asks for them (count_turns)
        self.reward.reset(self)
        obs = self._observe_all()
        infos = {a: self._info(a, 0.0) for a in self.agents}
        return obs, infos

    def step(self, actions: dict[str, Any]):
        if self._finished or not self.agents:
            raise EpisodeError("the episode has ended (or never started); call reset() before step()")
        requests = self._check_actions(actions)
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
        c = self.config
        args = (inputs or self.inputs).command_args() + [
            "--seed", str(seed),
            "--no-step-log", "true",
            "--no-warnings", "true",
            "--duration-log.disable", "true",
            "--time-to-teleport", str(c.time_to_teleport_s),
            # accumulated waiting over the whole trip, not SUMO's default 100 s window
            "--waiting-time-memory", str(int(c.episode_s) + 1),
        ]
        if self.tripinfo_file is not None:
            args += [
                "--tripinfo-output", str(self.tripinfo_file),
                "--tripinfo-output.write-unfinished", "true",
                "--tripinfo-output.write-undeparted", "true",
                "--summary-output", str(self.sumo_summary_file),
            ]
        if c.max_depart_delay_s is not None:
            args += ["--max-depart-delay", str(c.max_depart_delay_s)]
        if self.sim.gui:
            args += ["--start", "true", "--quit-on-end", "true"]
        return args + list(c.sumo_args)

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

    def _check_actions(self, actions: dict[str, Any]) -> dict[str, int]:
        requests: dict[str, int] = {}
        for agent, action in actions.items():
            n = self._n_stages.get(agent)
            if n is None:
                self._spec(agent)  # the one-line error naming the agents
            if type(action) is int or isinstance(action, np.integer):
                value = int(action)
            elif isinstance(action, np.ndarray) and action.size == 1 and np.issubdtype(action.dtype, np.integer):
                value = int(action.item())
            else:
                value = None
            if value is None or not 0 <= value < n:
                raise ConfigError(
                    f"action {action!r} for agent '{agent}' is outside its action space {self.action_space(agent)}; "
                    f"give an integer stage index 0..{n - 1}"
                )
            requests[agent] = value
        missing = [a for a in self.agents if a not in requests]
        if missing and not self._released:
            raise ConfigError(f"no action for agent(s) {', '.join(missing)}; give every live agent a stage index")
        return requests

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
        agent_queues = (self._agent_sum @ truth.lane_halting).tolist()
        total_queue = float(sum(agent_queues))
        metrics: dict[str, float] = {}
        for (delay_key, queue_key), delay, queue in zip(self._metric_keys, delays.values(), agent_queues):
            metrics[delay_key] = delay
            metrics[queue_key] = queue
        # edge queues and measured turning movements (for Max Pressure)
        self.edge_queues = dict(zip(self._edge_names, (self._edge_sum @ snap.lane_halting).tolist()))
        if self._count_turns:
            self.turns.update(snap.lane_ids, snap.accumulated_wait_s)
        acc = snap.accumulated_wait_s
        n_net = len(acc)
        arrived = snap.inserted - snap.running
        # live estimate, exact for flows; vehicles SUMO read ahead of their departure would count
        # too, so evaluations replace it with SUMO's own count (metrics.sumo_discarded)
        dropped = snap.loaded - snap.inserted - snap.waiting_to_enter
        network = {
            "time_s": snap.time_s,
            "avg_delay_s": float(sum(acc.values()) / n_net) if n_net else 0.0,
            "queue_veh": total_queue,
            # SUMO reports mg/s; g/l equals mg/ml
            "fuel_ml_s": snap.fuel_mg_s / self.config.fuel_density_g_per_l,
            "in_network": float(n_net),
            "loaded": float(snap.loaded),
            "departed": float(snap.inserted),
            "arrived": float(arrived),
            "backlog": float(snap.waiting_to_enter),
            "dropped": float(dropped),
            "teleports": float(snap.teleports),
        }
        network.update(metrics)
        self.step_metrics = network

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
