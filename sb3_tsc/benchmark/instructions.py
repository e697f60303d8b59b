"""The instructions section (``--instructions``): the modes section's side-by-side runs counted in
machine instructions under valgrind's cachegrind, a figure that does not move with the machine's
speed the way wall time does on a shared machine.

Each count is that of a fresh process running one measurement of the modes section for the whole
episode, less that of the same process run for one control step (start-up, imports and SUMO's
loading of the network), so that only the episode's steps are counted, as the wall times are.
Instructions are not time: memory stalls and cache misses are not counted, so the ratios here
stand beside the modes section's timed ratios, not in their place.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import re
import shutil
import subprocess
import sys
import tempfile
from typing import Any

from sb3_tsc.benchmark.modes import PEER_SPEEDUP

COUNTED = [("sumo", "SUMO alone"), ("random", "env, random"), ("sumo-rl", "sumo-rl, random")]
"""(modes-section mode, column) of the counted runs."""
ONE_STEP_S = 5.0  # the side-by-side rules' control step: the length of the start-up run
_REFS = re.compile(r"I\s+refs:\s+([\d,]+)")
_CHILD = "import json, sys; from sb3_tsc.benchmark.modes import measure_mode; measure_mode(*json.loads(sys.argv[1]))"


def valgrind() -> str:
    """The valgrind on the PATH (the section's one requirement beyond the toolkit)."""
    found = shutil.which("valgrind")
    if found is None:
        raise SystemExit("--instructions needs valgrind on the PATH (Debian: apt install valgrind)")
    return found


def count_process(mode: str, network: dict[str, Any], seconds: float, seed: int, work: str) -> int:
    """Instructions of one fresh process running ``mode`` on ``network`` for ``seconds``."""
    command = [valgrind(), "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null", sys.executable, "-c", _CHILD]
    done = subprocess.run([*command, json.dumps([mode, network, seconds, seed, work])], capture_output=True, text=True)
    found = _REFS.findall(done.stderr)
    if done.returncode != 0 or not found:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"the counted run of {mode} failed (exit {done.returncode}): {last}")
    return int(found[-1].replace(",", ""))


def count_episode(mode: str, network: dict[str, Any], seconds: float, seed: int, work: str) -> int:
    """Instructions of the episode's steps: the whole episode's process less the one-step one's."""
    with cf.ThreadPoolExecutor(2) as pool:  # each count runs in its own process: two at once on 2 cores
        whole = pool.submit(count_process, mode, network, seconds, seed, f"{work}/whole")
        start = pool.submit(count_process, mode, network, ONE_STEP_S, seed, f"{work}/start")
        return whole.result() - start.result()


def section_instructions(networks: dict[str, dict[str, Any]], seconds: float, seed: int, peer: bool) -> None:
    """Print the instructions section: per network, the counted runs in billions of instructions
    and, with the peer, this env's lead over it (the peer's count over this env's)."""
    counted = [c for c in COUNTED if peer or c[0] != "sumo-rl"]
    print(f"\n== instructions: {seconds:g} s episodes, seed {seed}, the modes section's rules; billions of instructions")
    print("   (valgrind's cachegrind, each run less the same process over one control step); not time: memory stalls are not counted")
    header = "".join(f"{label:>17}" for _, label in counted)
    print(f"{'network':<44}{header}{'env / SUMO':>12}  {'this env over the peer' if peer else ''}")
    with tempfile.TemporaryDirectory() as work:
        for k, (name, network) in enumerate(networks.items()):
            counts = {mode: count_episode(mode, network, seconds, seed, f"{work}/{k}/{mode}") for mode, _ in counted}
            cells = "".join(f"{counts[mode] / 1e9:>17.2f}" for mode, _ in counted)
            verdict = ""
            if peer:
                lead = counts["sumo-rl"] / counts["random"]
                verdict = f"{lead:.2f}x (>= {PEER_SPEEDUP:g}x {'met' if lead >= PEER_SPEEDUP else 'MISSED'})"
            print(f"{name[:43]:<44}{cells}{counts['random'] / counts['sumo']:>11.2f}x  {verdict}", flush=True)
