"""The benchmark that ``experiments/bench.py`` runs: where the wall time goes, how far the env is
from SUMO's own speed, and what parallel processes buy. One module per section (modes, scaling,
memory, parallel and cluster), beside the timing, networks, settings and options they share.

Each measurement is a module-level function, so a spawned process can import and run it."""

from sb3_tsc.benchmark.command import main
from sb3_tsc.benchmark.options import make_parser

__all__ = ["main", "make_parser"]
