"""The modes section: on each network, SUMO alone, the env beside its replay in bare SUMO, the
peer, training and evaluation, each measured in its own process, and the table of their figures."""

from __future__ import annotations

import statistics
import tempfile
from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.peer import run_peer
from sb3_tsc.benchmark.runs import run_env, run_evaluation, run_replay, run_sumo_alone, run_training
from sb3_tsc.benchmark.timing import in_child, peak_rss_mb, time_sumo_steps

# (mode, label, target): None has no target, "env" is held against its replay, "peer" against the
# env's random actions (the peer on this env's SUMO options; "peer-own": on its own, no target), a
# number is the least share of wall time in SUMO's step, in %
MODES = [
    ("sumo", "SUMO alone (the net's programs)", None),
    ("max-pressure", "env, Max Pressure", "env"),
    ("random", "env, random actions", "env"),
    ("sumo-rl", "sumo-rl 1.4.5, random actions", "peer"),
    ("sumo-rl-own", "  the same, its own waiting memory", "peer-own"),
    ("training", "S2R2L training, one at a time", 85.0),
    ("training-batched", "  the same, batched updates", 85.0),
    ("evaluation", "greedy evaluation, all learners", 90.0),
]
REPLAY_LIMIT = 1.25  # env wall time over the replay's, at most
PYTHON_US_PER_DECISION = 25.0
PEER_SPEEDUP = 1.2  # the peer's wall time over this env's (random actions), at least
PEER_DEFAULT_MEMORY_S = 1000  # sumo-rl 1.4.5's default waiting_time_memory


def measure_mode(mode: str, network: dict[str, Any], seconds: float, seed: int, work: str) -> dict[str, Any]:
    """Child process: one mode on one network; wall time, SUMO step time, peak RSS (and, for the
    env modes, the run's steps and signal states for the replay)."""
    if mode in ("sumo-rl", "sumo-rl-own"):
        return run_peer(network, seconds, seed, same_sumo=mode == "sumo-rl")
    if mode in ("training", "training-batched", "evaluation"):
        import torch

        torch.set_num_threads(1)
        # process start-up is not the toolkit's cost: torch builds its optimizer machinery on first
        # use, and SB3 and TensorBoard take a moment to import
        torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=0.1)
        import sb3_tsc.runner.checkpoint  # noqa: F401
        import sb3_tsc.runner.evaluation  # noqa: F401
        import sb3_tsc.runner.training  # noqa: F401
    timers = time_sumo_steps(record=mode in ("max-pressure", "random"))
    work_dir = Path(work)
    if mode == "sumo":
        wall, steps = run_sumo_alone(network, seconds, seed, work_dir)
    elif mode in ("max-pressure", "random"):
        wall, steps = run_env(mode, network, seconds, seed, work_dir)
    elif mode in ("training", "training-batched"):
        wall, steps = run_training(network, seconds, seed, work_dir, batched=mode == "training-batched")
    elif mode == "evaluation":
        wall, steps = run_evaluation(network, seconds, seed, work_dir)
    else:
        raise ValueError(mode)
    from sb3_tsc.env.topology import read_traffic_lights

    start_s = sum(t.start_s for t in timers)
    result = {"wall_s": wall - start_s, "step_s": sum(t.step_s for t in timers), "control_steps": steps, "rss_mb": peak_rss_mb()}
    result["agents"] = len(read_traffic_lights(network["net"]))
    if mode in ("max-pressure", "random"):
        result["replay"] = (timers[0].ops, timers[0].command_args)
    return result


def replay_in_child(ops: list, command_args: list[str], subscribed: bool = False) -> dict[str, float]:
    """Child process: ``run_replay`` and its peak RSS."""
    wall_s, read_s = run_replay(ops, command_args, subscribed)
    return {"wall_s": wall_s, "read_s": read_s, "rss_mb": peak_rss_mb()}


def section_modes(networks: dict[str, dict[str, Any]], seconds: float, seed: int, peer: bool, pairs: int = 1) -> None:
    """Print the modes section: one row per network and mode, with its targets' verdicts (with the
    peer, the median of ``pairs`` pairs of runs, this env's with random actions and the peer's)."""
    print(f"\n== modes: {seconds:g} s episodes, seed {seed}; 5 s decisions, 3 s yellow, 10/60 s min/max green")
    print("   Python per decision: wall time outside SUMO's step per agent and control step. x replay: wall time over")
    print("   bare SUMO replaying the same run's steps and signal changes (no subscriptions, no outputs): the true limit.")
    print("   read floor: that replay reading the env's one vehicle subscription after each step, over the bare replay;")
    print("   what any env reading every vehicle once per control step pays before its own Python, and (us) the Python")
    print("   of taking the subscription's results alone, per decision: no such env spends less per decision.")
    print(f"{'network':<38}{'mode':<34}{'sim s/wall s':>12}{'in SUMO step':>14}{'Python/dec.':>12}{'x replay':>9}{'read floor':>15}{'peak RSS':>10}  target")
    with tempfile.TemporaryDirectory() as work:
        for name, network in networks.items():
            folder = Path(work) / "".join(c if c.isalnum() else "-" for c in name)  # one folder per network
            random_wall = floor_wall = None
            for row, (mode, label, target) in enumerate(m for m in MODES if peer or not m[0].startswith("sumo-rl")):
                r = in_child(measure_mode, mode, network, seconds, seed, str(folder))
                share = 100 * r["step_s"] / r["wall_s"]
                per_decision_us = 1e6 * (r["wall_s"] - r["step_s"]) / (r["control_steps"] * r["agents"])
                ratio, floor, verdicts = "", "", []
                if "replay" in r:
                    replay = in_child(replay_in_child, *r["replay"])
                    subscribed = in_child(replay_in_child, *r["replay"], True)
                    x = r["wall_s"] / replay["wall_s"]
                    read_us = 1e6 * subscribed["read_s"] / (r["control_steps"] * r["agents"])
                    ratio, floor = f"{x:.2f}", f"{subscribed['wall_s'] / replay['wall_s']:.2f}, {read_us:.0f} us"
                    verdicts += [f"<= {REPLAY_LIMIT:g}x {'met' if x <= REPLAY_LIMIT else 'MISSED'}"]
                    verdicts += [f"< {PYTHON_US_PER_DECISION:g} us {'met' if per_decision_us < PYTHON_US_PER_DECISION else 'MISSED'}"]
                if mode == "random":
                    random_wall = r["wall_s"]
                    floor_wall = subscribed["wall_s"] if "replay" in r else None  # no env reading every vehicle runs faster
                if target == "peer" and random_wall is not None:
                    ratios = [r["wall_s"] / random_wall]
                    # the peer's wall time over this env's read floor: the most any env reading every vehicle could be ahead
                    floors = [r["wall_s"] / floor_wall] if floor_wall else []
                    for _ in range(pairs - 1):  # the same episodes again, in turn: machine noise, not traffic
                        ours = in_child(measure_mode, "random", network, seconds, seed, str(folder))
                        theirs = in_child(measure_mode, "sumo-rl", network, seconds, seed, str(folder))
                        ratios.append(theirs["wall_s"] / ours["wall_s"])
                        if floors:  # this pair's own floor: the replay of its env run, reading the subscription
                            floors.append(theirs["wall_s"] / in_child(replay_in_child, *ours["replay"], True)["wall_s"])
                    speedup = statistics.median(ratios)
                    spread = f", {len(ratios)} pairs {min(ratios):.2f}-{max(ratios):.2f}" if len(ratios) > 1 else ""
                    verdicts += [f"this env {speedup:.2f}x its speed{' (median' + spread + ')' if spread else ''} (>= {PEER_SPEEDUP:g}x {'met' if speedup >= PEER_SPEEDUP else 'MISSED'})"]
                    if floors:
                        most = statistics.median(floors)
                        below = " (the target is below that floor)" if most < PEER_SPEEDUP else ""
                        verdicts += [f"read floor: at most {most:.2f}x{' (median)' if len(floors) > 1 else ''}{below}"]
                if target == "peer-own" and random_wall is not None:  # one run: how much the option matters
                    verdicts += [f"this env {r['wall_s'] / random_wall:.2f}x its speed (one run; sumo-rl's default {PEER_DEFAULT_MEMORY_S} s memory, no target)"]
                if isinstance(target, float):
                    verdicts += [f">= {target:g} % in step {'met' if share >= target else 'MISSED'}"]
                python = f"{per_decision_us:.0f} us" if mode != "sumo" else "-"
                print(
                    f"{name if row == 0 else '':<38}{label:<34}{seconds / r['wall_s']:>12.0f}{share:>12.1f} %{python:>12}{ratio:>9}{floor:>15}"
                    f"{r['rss_mb']:>7.0f} MB  {'; '.join(verdicts)}",
                    flush=True,
                )
