"""Start and stop SUMO through libsumo (default) or TraCI.

libsumo runs SUMO inside this process and allows one simulation per process: a second
``libsumo.start`` silently replaces the first. ``Simulation`` therefore refuses to start a second
live libsumo simulation in the same process and says how to get two (close the first, use
``backend="traci"``, or run them in separate processes). TraCI runs SUMO as a child process and
supports any number of simulations, and ``sumo-gui``.
"""

from __future__ import annotations

import itertools
import os
import sys
import weakref
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError, ScenarioError
from sb3_tsc.sumo_tools import find_binary

BACKENDS = ("libsumo", "traci")

_libsumo_owner: "weakref.ref[Simulation] | None" = None
_labels = itertools.count()


def libsumo_running() -> bool:
    """True while a libsumo simulation is live in this process (a second one must use TraCI)."""
    owner = _libsumo_owner() if _libsumo_owner is not None else None
    return owner is not None and owner.running


class Simulation:
    """One running SUMO simulation.

    Parameters
    ----------
    backend:
        ``"libsumo"`` (fast, in-process) or ``"traci"`` (child process; needed for ``gui``).
    gui:
        Run ``sumo-gui`` (TraCI only).
    """

    def __init__(self, backend: str = "libsumo", gui: bool = False) -> None:
        if backend not in BACKENDS:
            raise ConfigError(f"unknown backend '{backend}'; choose one of {', '.join(BACKENDS)}")
        if gui and backend == "libsumo":
            raise ConfigError("libsumo cannot show sumo-gui; use backend='traci' with gui=True")
        self.backend = backend
        self.gui = gui
        self.api: Any = None  # the libsumo module or a traci.Connection: same call API
        self._label: str | None = None

    @property
    def running(self) -> bool:
        return self.api is not None

    def start(self, args: list[str]) -> Any:
        """Start SUMO with command-line ``args`` (without the binary) and return the API handle."""
        global _libsumo_owner
        if self.running:
            self.close()
        if self.gui and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise ConfigError("--gui needs a display and none is set (DISPLAY is empty); run on a desktop, forward X (ssh -X), or drop --gui")
        binary = find_binary("sumo-gui" if self.gui else "sumo")
        if self.backend == "libsumo":
            owner = _libsumo_owner() if _libsumo_owner is not None else None
            if owner is not None and owner is not self and owner.running:
                raise ConfigError(
                    "another environment in this process is already running a libsumo simulation "
                    "(libsumo allows one per process); close it first, pass backend='traci', "
                    "or run the second environment in its own process"
                )
            import libsumo

            try:
                libsumo.start([binary, *args])
            except Exception as exc:  # libsumo raises TraCIException with SUMO's own message
                raise ScenarioError(f"SUMO could not start: {_one_line(exc)}") from None
            self.api = libsumo
            _libsumo_owner = weakref.ref(self)
        else:
            import contextlib
            import io
            import tempfile

            import traci

            self._label = f"sb3_tsc_{next(_labels)}"
            # SUMO runs in its own process: its error goes to its stderr, so keep a copy to quote
            # (and keep TraCI's connection retries off the user's screen)
            with tempfile.TemporaryDirectory(prefix="sb3_tsc_sumo_") as folder:
                error_log = Path(folder) / "errors.txt"
                logged = args if "--error-log" in args else [*args, "--error-log", str(error_log)]
                try:
                    with contextlib.redirect_stdout(io.StringIO()):
                        traci.start([binary, *logged], label=self._label)
                except Exception as exc:
                    cause = _sumo_error(error_log, wait_s=2.0) or _one_line(exc)
                    raise ScenarioError(f"SUMO could not start: {cause}") from None
            self.api = traci.getConnection(self._label)
        return self.api

    def close(self) -> None:
        """Stop the simulation (safe to call twice)."""
        global _libsumo_owner
        if self.api is None:
            return
        try:
            self.api.close()
        except Exception:  # the simulation may already be gone (e.g. the GUI was closed)
            pass
        if self.backend == "libsumo" and _libsumo_owner is not None and _libsumo_owner() is self:
            _libsumo_owner = None
        self.api = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass


def _sumo_error(error_log: Path, wait_s: float = 0.0) -> str | None:
    """SUMO's own error lines from its ``--error-log``, as one line (None if it wrote none);
    waits up to ``wait_s`` for SUMO, which may still be quitting, to write them."""
    import time

    deadline = time.monotonic() + wait_s
    while not (error_log.is_file() and "Error:" in error_log.read_text(errors="replace")) and time.monotonic() < deadline:
        time.sleep(0.05)
    if not error_log.is_file():
        return None
    lines = [line.strip() for line in error_log.read_text(errors="replace").splitlines()]
    errors = [line.removeprefix("Error: ") for line in lines if line.startswith("Error:")]
    return " ".join(errors) or None


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__
