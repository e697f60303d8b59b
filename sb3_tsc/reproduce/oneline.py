"""Command lines of the reproduce modules run with ``python -m``: errors in one line, exit code 2."""

from __future__ import annotations

import argparse
import sys
from typing import Callable

from sb3_tsc.errors import ConfigError

INTERNAL_ERROR = 3
"""Exit code of an unexpected failure (1 is kept for "the check found a difference")."""


class OneLineParser(argparse.ArgumentParser):
    """A parser whose errors are one line (exit code 2), with no usage dump."""

    def error(self, message: str) -> None:
        self.exit(2, f"{self.prog}: error: {message}; see --help\n")


def run_command(prog: str, body: Callable[[], int], debug: bool = False) -> int:
    """Run ``body`` and return its exit code; a user error becomes one line and exit code 2.

    Parameters
    ----------
    prog:
        Name printed before an error.
    body:
        The command itself.
    debug:
        Let every exception through with its traceback.
    """
    try:
        return body()
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if debug:
            raise
        text = " ".join(str(exc).split())
        if isinstance(exc, ConfigError):
            print(f"{prog}: error: {text}", file=sys.stderr)
            return 2
        if isinstance(exc, OSError):
            where = f" '{exc.filename}'" if exc.filename else ""
            print(f"{prog}: error: cannot use{where}: {exc.strerror or text}; check the path and its permissions", file=sys.stderr)
            return 2
        print(f"{prog}: internal error {type(exc).__name__}: {text or 'no message'}; rerun with --debug for the traceback", file=sys.stderr)
        return INTERNAL_ERROR
