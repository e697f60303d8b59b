"""Locate SUMO's binaries without asking the user to set SUMO_HOME.

The ``eclipse-sumo`` wheel ships ``netconvert``, ``sumo`` and ``sumo-gui`` inside the ``sumo``
Python package; a system installation is used when ``SUMO_HOME`` is set or the binaries are
on ``PATH``. Nothing here runs at import time.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from sb3_tsc.errors import ConfigError


def sumo_home() -> Path | None:
    """The SUMO installation directory: the pip package's, else ``$SUMO_HOME``, else None."""
    try:
        import sumo  # the eclipse-sumo wheel

        return Path(sumo.SUMO_HOME)
    except (ImportError, AttributeError):
        pass
    env = os.environ.get("SUMO_HOME")
    return Path(env) if env else None


def find_binary(name: str) -> str:
    """Absolute path of a SUMO binary such as ``netconvert`` or ``sumo-gui``.

    Parameters
    ----------
    name:
        Binary name without extension.
    """
    home = sumo_home()
    if home is not None:
        for candidate in (home / "bin" / name, home / "bin" / f"{name}.exe"):
            if candidate.is_file():
                return str(candidate)
    found = shutil.which(name)
    if found:
        return found
    raise ConfigError(
        f"SUMO binary '{name}' not found; install it with 'pip install eclipse-sumo' "
        "or set SUMO_HOME to a SUMO installation"
    )


def run_tool(name: str, args: list[str], cwd: Path | None = None) -> None:
    """Run a SUMO command-line tool, raising ``ConfigError`` with its message on failure."""
    cmd = [find_binary(name), *args]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        last = (proc.stderr or proc.stdout).strip().splitlines()
        detail = last[-1] if last else f"exit code {proc.returncode}"
        raise ConfigError(f"{name} failed: {detail}")
