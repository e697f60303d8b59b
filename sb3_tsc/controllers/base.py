"""The controller interface."""

from __future__ import annotations

from typing import Any, Protocol


class Controller(Protocol):
    """Chooses a stage request for every agent each control step.

    A controller may also define ``prepare(env)``, called once before the first ``reset``: the
    place to hand SUMO files it must load at its start (``env.load_additional_file``).
    """

    def reset(self, env: Any) -> None:
        """Called after the simulation (re)starts."""

    def act(self, env: Any) -> dict[str, int]:
        """Stage request per agent for the next control step."""
