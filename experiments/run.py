"""Command line of sb3-tsc.

    python experiments/run.py                      # the main job (see sb3_tsc.cli.commands.MAIN_JOB)
    python experiments/run.py train --scheme s2r2l --episodes 50 --out runs/s2r2l
    python experiments/run.py train --resume runs/s2r2l
    python experiments/run.py evaluate --checkpoint runs/s2r2l --demand test
    python experiments/run.py evaluate --controller max-pressure --demand test --seconds 20000
    python experiments/run.py compare --controllers max-pressure fixed-time

The commands live in :mod:`sb3_tsc.cli`; this script hands them the run configurations and plans
of ``experiments/configs/``. Bad input prints one line naming the problem and exits with code 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sb3_tsc import cli

CONFIGS = Path(__file__).resolve().parent / "configs"


def make_parser() -> argparse.ArgumentParser:
    return cli.make_parser(CONFIGS)


def main(argv: list[str] | None = None) -> int:
    return cli.main(argv, CONFIGS)


if __name__ == "__main__":
    sys.exit(main())
