"""The controller interface."""

from __future__ import annotations

from typing import Any, Protocol


class Controller(Protocol):
    """Chooses a stage request for every agent each control step."""

    def reset(self, env: Any) -> None:
        """Called after the simulation (re)starts."""

    def act(self, env: Any) -> dict[str, int]:
        """Stage request per agent for the next control step."""
