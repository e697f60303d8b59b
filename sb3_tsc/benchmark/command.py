"""The benchmark's command: parse the options, check the peer, then run the chosen sections in order."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from sb3_tsc.benchmark.instructions import section_instructions, valgrind
from sb3_tsc.benchmark.memory import section_memory
from sb3_tsc.benchmark.modes import section_modes
from sb3_tsc.benchmark.networks import NETWORK_KEYS, PEER_MAP_KEYS, benchmark_networks
from sb3_tsc.benchmark.options import make_parser
from sb3_tsc.benchmark.parallel import section_cluster, section_parallel
from sb3_tsc.benchmark.peer import peer_package
from sb3_tsc.benchmark.race import section_race
from sb3_tsc.benchmark.scaling import section_scaling
from sb3_tsc.benchmark.training import section_training
from sb3_tsc.benchmark.zones import section_zones


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark with the options in ``argv`` (the command line's when None); 0 when done."""
    p = make_parser()
    args = p.parse_args(argv)
    peer_maps = [name for name in PEER_MAP_KEYS if name in args.networks]
    if peer_maps and args.peer is None and args.networks != list(NETWORK_KEYS):
        p.error(f"--networks {' '.join(peer_maps)}: the RESCO maps are run beside the peer; add --peer sumo-rl or leave them out")
    networks_needed = "modes" not in args.skip or args.instructions
    try:  # checked now: the sections need them only after their networks are built
        if args.peer == "sumo-rl" and networks_needed:
            peer_package()
        if args.instructions:
            valgrind()
    except SystemExit as exc:
        p.error(str(exc))

    import platform

    import libsumo

    print(f"sb3-tsc benchmark: Python {platform.python_version()}, {libsumo.getVersion()[1]}")
    started = time.perf_counter()
    if networks_needed:
        with tempfile.TemporaryDirectory() as folder:
            networks = benchmark_networks(Path(folder), args.seconds, args.seed, args.peer == "sumo-rl", args.networks)
            if "modes" not in args.skip:
                section_modes(networks, args.seconds, args.seed, args.peer == "sumo-rl", args.peer_pairs)
            if args.instructions:
                section_instructions(networks, args.seconds, args.seed, args.peer == "sumo-rl")
    if "scaling" not in args.skip and args.scaling:
        section_scaling(args.scaling, args.scaling_seconds, args.seed)
    if "memory" not in args.skip:
        section_memory(args.memory_seconds, args.seed)
    if "parallel" not in args.skip:
        section_parallel(args.sweep_runs, args.sweep_seconds, args.train_episodes, args.train_seconds, args.seed)
    if "cluster" not in args.skip:
        section_cluster(args.sweep_runs, args.sweep_seconds)
    if "training" not in args.skip:
        section_training(args.training_seconds, args.training_episodes, args.training_maps, args.seed)
    if "zones" not in args.skip:
        section_zones(args.training_maps, args.zones_seconds, args.seed)
    if "race" not in args.skip:
        section_race(args.race_seconds, args.race_episodes, args.race_every, args.race_maps, args.seed)
    print(f"\nbenchmark wall time {time.perf_counter() - started:.0f} s")
    return 0
