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

            # SUMO runs in this process and prints why it refuses an option to the stderr file
            # descriptor, raising only "Process Error": hold that output to quote it
            with _HeldStderr() as held:
                try:
                    libsumo.start([binary, *args])
                    failure = None
                except Exception as exc:  # libsumo's TraCIException
                    failure = exc
            if failure is not None:
                raise ScenarioError(f"SUMO could not start: {_reason(held.text, failure)}") from None
            held.replay()  # SUMO's warnings, as the user would have seen them
            self.api = libsumo
            _libsumo_owner = weakref.ref(self)
        else:
            self.api = self._start_traci([binary, *args])
        return self.api

    def _start_traci(self, command: list[str]) -> Any:
        """Start SUMO as a child process and connect to it; its stderr is held until it listens,
        so a refusal is quoted in one line, then relayed as before."""
        import contextlib
        import io
        import subprocess

        import traci
        from sumolib.miscutils import getFreeSocketPort

        self._label = f"sb3_tsc_{next(_labels)}"
        for attempt in range(PORT_ATTEMPTS):
            port = getFreeSocketPort()
            process = subprocess.Popen([*command, "--remote-port", str(port)], stderr=subprocess.PIPE)
            relay = _StderrRelay(process.stderr)
            try:
                with contextlib.redirect_stdout(io.StringIO()):  # TraCI prints its connection retries
                    traci.init(port, label=self._label, proc=process)
            except Exception as exc:  # TraCIException (SUMO quit), FatalTraCIError (it never listened)
                if process.poll() is None:
                    process.kill()
                process.wait()
                relay.finish(timeout_s=5.0)
                reason = _reason("".join(relay.held), exc)
                if "Address already in use" in reason and attempt + 1 < PORT_ATTEMPTS:
                    continue  # another process took the free port first: try another one
                raise ScenarioError(f"SUMO could not start: {reason}") from None
            relay.release()
            return traci.getConnection(self._label)
        raise AssertionError("unreachable")  # the last attempt returns or raises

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


PORT_ATTEMPTS = 3
# what libsumo and TraCI say when SUMO quit: SUMO's own lines say why
GENERIC_FAILURES = ("Process Error", "TraCI server already finished", "Connection closed by SUMO.")


def _reason(stderr_text: str, exc: BaseException) -> str:
    """Why SUMO did not start, in one line: the ``Error:`` lines it printed, then the exception's
    text unless that says nothing more."""
    errors = [line.strip().removeprefix("Error:").strip() for line in stderr_text.splitlines() if line.strip().startswith("Error:")]
    said = " ".join(e for e in errors if e)
    text = _one_line(exc)
    if said and (text in GENERIC_FAILURES or text in said):
        return said
    return f"{said} {text}" if said else text


class _HeldStderr:
    """Holds what this process writes to its stderr file descriptor (C++ code included) while
    the ``with`` block runs; ``text`` has it afterwards, :meth:`replay` writes it out."""

    def __enter__(self) -> "_HeldStderr":
        self.text = ""
        self._saved: int | None = None
        try:
            sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError, AttributeError):  # no stderr descriptor: nothing to hold
            return self
        import tempfile

        self._file = tempfile.TemporaryFile()
        os.dup2(self._file.fileno(), 2)
        self._saved = saved
        return self

    def __exit__(self, *exc_info: Any) -> None:
        if self._saved is None:
            return
        try:
            sys.stderr.flush()
        except (OSError, ValueError):
            pass
        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._file.seek(0)
        self.text = self._file.read().decode(errors="replace")
        self._file.close()

    def replay(self) -> None:
        if self.text:
            os.write(2, self.text.encode())


class _StderrRelay:
    """Reads a child's stderr on a thread: holds its lines until :meth:`release`, then passes
    them on to this process's stderr (always draining it, so SUMO never blocks on a full pipe)."""

    def __init__(self, stream: Any) -> None:
        import threading

        self.held: list[str] = []
        self._released = False
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream: Any) -> None:
        for raw in iter(stream.readline, b""):
            line = raw.decode(errors="replace")
            with self._lock:
                if not self._released:
                    self.held.append(line)
                    continue
            _write_stderr(line)
        stream.close()

    def release(self) -> None:
        with self._lock:
            self._released = True
            held, self.held = self.held, []
        for line in held:
            _write_stderr(line)

    def finish(self, timeout_s: float) -> None:
        """Wait for the child's stderr to close (it has quit), up to ``timeout_s``."""
        self._thread.join(timeout_s)


def _write_stderr(text: str) -> None:
    try:
        sys.stderr.write(text)
        sys.stderr.flush()
    except (OSError, ValueError):  # stderr closed (e.g. at exit): drop the line, keep draining
        pass


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def episode_options(config: Any, seed: int, tripinfo_file: Path | None, summary_file: Path | None, gui: bool = False) -> list[str]:
    """SUMO's options for one episode of an env with settings ``config`` (its inputs aside).

    Parameters
    ----------
    config:
        The env's :class:`~sb3_tsc.env.config.EnvConfig`.
    seed:
        SUMO's seed for the episode.
    tripinfo_file, summary_file:
        Where SUMO writes its trip and summary outputs (None: no outputs).
    gui:
        The run shows in sumo-gui (it starts and quits by itself).
    """
    args = [
        "--seed", str(seed),
        "--no-step-log", "true",
        "--no-warnings", "true",
        "--duration-log.disable", "true",
        "--time-to-teleport", str(config.time_to_teleport_s),
        # accumulated waiting over the whole trip, not SUMO's default 100 s window
        "--waiting-time-memory", str(int(config.episode_s) + 1),
    ]  # fmt: skip
    if tripinfo_file is not None:
        args += [
            "--tripinfo-output", str(tripinfo_file),
            "--tripinfo-output.write-unfinished", "true",
            "--tripinfo-output.write-undeparted", "true",
            "--summary-output", str(summary_file),
        ]  # fmt: skip
    if config.max_depart_delay_s is not None:
        args += ["--max-depart-delay", str(config.max_depart_delay_s)]
    if gui:
        args += ["--start", "true", "--quit-on-end", "true"]
    return args + list(config.sumo_args)
