"""SUMO's programs and files, without asking the user to set SUMO_HOME.

The ``eclipse-sumo`` wheel ships ``netconvert``, ``sumo`` and ``sumo-gui`` inside the ``sumo``
Python package, where ``sumolib.checkBinary`` finds them (it also honours ``SUMO_HOME`` and
``<NAME>_BINARY``); a binary on ``PATH`` is the last resort. Nothing here runs at import time.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

from sb3_tsc.errors import ConfigError, ScenarioError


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
    import sumolib

    candidate = sumolib.checkBinary(name)  # returns the bare name when it finds nothing
    if os.path.isfile(candidate):
        return candidate
    found = shutil.which(candidate)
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


def check_sumo_xml(path: Path, root_tags: tuple[str, ...], what: str) -> None:
    """Fail with a one-line message unless ``path`` exists and is SUMO XML of the given kind."""
    if not path.is_file():
        raise ScenarioError(f"{what} '{path}' does not exist; check the path")
    try:
        for _event, elem in ET.iterparse(path, events=("start",)):
            tag = elem.tag
            break
        else:
            raise ET.ParseError("empty document")
    except ET.ParseError as exc:
        raise ScenarioError(f"{what} '{path}' is not SUMO XML ({exc}); give a file written by SUMO's tools") from None
    if tag not in root_tags:
        raise ScenarioError(
            f"{what} '{path}' has root element <{tag}>, expected <{'> or <'.join(root_tags)}>; give a SUMO {what}"
        )
