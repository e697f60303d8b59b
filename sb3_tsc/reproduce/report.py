"""Tables and figures of the reproduced experiments (filled in per experiment)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def write_reports(experiments: list[str], root: Path, scale: Any, plan: dict[str, Any]) -> list[Path]:
    return []
