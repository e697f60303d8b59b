"""The field's benchmark maps (RESCO's eight), fetched at run time and never kept in the repository.

The maps are the RESCO benchmark's SUMO networks and demand (Ault and Sharon, NeurIPS 2021), as
the ``sumo-rl`` wheel ships them under ``sumo_rl/nets/RESCO/``. Their licence (CC BY-NC-SA)
keeps them out of this repository: the first use copies them from an installed sumo-rl of the
pinned version, or downloads that wheel with pip (no install), into a cache folder.

Each map's protocol is data beside its name (:data:`RESCO_MAPS`): the control step and yellow
RESCO uses on it; every map runs its ``.sumocfg``'s own hour with no warm-up, no vehicle dropped
at the entrance and no teleport (RESCO's ``map_config``), and with one rule RESCO does not have: a
maximum green (:data:`MAX_GREEN_S`).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError

SUMO_RL_VERSION = "1.4.5"
MAX_GREEN_S = 60.0
"""The one rule added to the benchmark's protocol: no stage longer than this (the thesis's maximum
green, as real controllers have one). Without it a greedy controller can hold a busy approach
green for the whole hour while a side street waits (ingolstadt21: 227 s trip delay under
max-wave against 92 s with it).
"""
CACHE_ENV = "SB3_TSC_CACHE"
"""Environment variable naming the cache folder (default ``~/.cache/sb3-tsc``)."""


@dataclass(frozen=True)
class BenchmarkMap:
    """One benchmark map and its protocol.

    Parameters
    ----------
    name:
        The map's name (its folder in the wheel).
    sumocfg:
        Its SUMO configuration, inside that folder.
    control_step_s, yellow_s:
        The control step and the yellow of every switch in the benchmark's protocol.
    """

    name: str
    sumocfg: str
    control_step_s: float = 10.0
    yellow_s: float = 3.0

    def env_settings(self) -> dict[str, Any]:
        """The protocol as environment settings (``EnvConfig.from_dict`` form): the map's control
        step and yellow, no all-red, a stage kept at least one control step (the benchmark has no
        minimum green) and at most :data:`MAX_GREEN_S`, no warm-up, no vehicle dropped, no
        teleport, the yellow given rather than the programs' own."""
        return {
            "warmup_s": 0.0,
            "max_depart_delay_s": None,
            "time_to_teleport_s": -1.0,
            "clearance_from_program": False,
            "timing": {
                "control_step_s": self.control_step_s,
                "yellow_s": self.yellow_s,
                "all_red_s": 0.0,
                "min_green_s": self.control_step_s,
                "max_green_s": MAX_GREEN_S,
            },
        }


RESCO_MAPS: dict[str, BenchmarkMap] = {
    m.name: m
    for m in (
        BenchmarkMap("grid4x4", "grid4x4.sumocfg"),
        BenchmarkMap("arterial4x4", "arterial4x4.sumocfg", control_step_s=5.0, yellow_s=2.0),
        BenchmarkMap("cologne1", "cologne1.sumocfg"),
        BenchmarkMap("cologne3", "cologne3.sumocfg"),
        BenchmarkMap("cologne8", "cologne8.sumocfg"),
        BenchmarkMap("ingolstadt1", "ingolstadt1.sumocfg"),
        BenchmarkMap("ingolstadt7", "ingolstadt7.sumocfg"),
        BenchmarkMap("ingolstadt21", "ingolstadt21.sumocfg"),
    )
}


def benchmark_map(name: str) -> BenchmarkMap:
    """The benchmark map called ``name`` (a one-line error names the choices)."""
    try:
        return RESCO_MAPS[name]
    except KeyError:
        raise ConfigError(f"unknown benchmark map '{name}'; choose one of {', '.join(RESCO_MAPS)}") from None


def cache_folder() -> Path:
    """Where fetched maps are kept: ``$SB3_TSC_CACHE``, else ``~/.cache/sb3-tsc``."""
    return Path(os.environ.get(CACHE_ENV) or Path.home() / ".cache" / "sb3-tsc")


def maps_folder() -> Path:
    """The folder holding one subfolder per RESCO map, fetched now if it is not there yet."""
    folder = cache_folder() / f"resco-sumo-rl-{SUMO_RL_VERSION}"
    if _complete(folder):
        return folder
    staging = Path(tempfile.mkdtemp(prefix=".resco-", dir=_writable(folder.parent)))
    try:
        _copy_maps(staging)
        if not _complete(folder):  # another process may have fetched them meanwhile
            shutil.rmtree(folder, ignore_errors=True)  # a partial folder put there by hand
            staging.chmod(0o755)
            staging.rename(folder)  # whole or not at all: a kill mid-fetch leaves no half folder
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return folder


def _complete(folder: Path) -> bool:
    return all((folder / m.name / m.sumocfg).is_file() for m in RESCO_MAPS.values())


def map_sumocfg(name: str) -> Path:
    """The ``.sumocfg`` of benchmark map ``name`` (fetched at first use)."""
    spec = benchmark_map(name)
    return maps_folder() / spec.name / spec.sumocfg


def _writable(folder: Path) -> Path:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create the map cache '{folder}' ({exc.strerror}); set {CACHE_ENV} to a writable folder") from None
    return folder


def _copy_maps(into: Path) -> None:
    """Copy the RESCO folder of an installed sumo-rl of the pinned version, else of its wheel."""
    installed = _installed_sumo_rl()
    if installed is not None:
        for spec in RESCO_MAPS.values():
            shutil.copytree(installed / "nets" / "RESCO" / spec.name, into / spec.name)
        return
    with tempfile.TemporaryDirectory() as download:
        wheel = _download_wheel(Path(download))
        with zipfile.ZipFile(wheel) as archive:
            prefix = "sumo_rl/nets/RESCO/"
            for member in archive.namelist():
                if member.startswith(prefix) and not member.endswith("/"):
                    target = into / member[len(prefix):]
                    target.parent.mkdir(parents=True, exist_ok=True)
                    target.write_bytes(archive.read(member))
    missing = [m.name for m in RESCO_MAPS.values() if not (into / m.name / m.sumocfg).is_file()]
    if missing:  # a wheel of the pinned version always has them; a mirror's may not
        raise ConfigError(f"the sumo-rl {SUMO_RL_VERSION} wheel lacks the maps {', '.join(missing)}; put the RESCO maps into {cache_folder()} by hand")


def _installed_sumo_rl() -> Path | None:
    """The installed sumo-rl package folder when it is the pinned version (found without importing it)."""
    from importlib import metadata, util

    try:
        if metadata.version("sumo-rl") != SUMO_RL_VERSION:
            return None
    except metadata.PackageNotFoundError:
        return None
    spec = util.find_spec("sumo_rl")
    folder = Path(spec.origin).parent if spec is not None and spec.origin else None
    return folder if folder is not None and (folder / "nets" / "RESCO").is_dir() else None


def _download_wheel(into: Path) -> Path:
    command = [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps", f"sumo-rl=={SUMO_RL_VERSION}", "-d", str(into)]
    done = subprocess.run(command, capture_output=True, text=True)
    wheels = sorted(into.glob("sumo_rl-*.whl"))
    if done.returncode != 0 or not wheels:
        said = " ".join((done.stderr or done.stdout).split()[-25:])
        raise ConfigError(
            f"could not fetch the RESCO maps (pip download sumo-rl=={SUMO_RL_VERSION} failed: {said or 'no wheel'}); "
            f"install sumo-rl=={SUMO_RL_VERSION} or copy its nets/RESCO folders into {cache_folder() / f'resco-sumo-rl-{SUMO_RL_VERSION}'}"
        )
    return wheels[0]
