"""IDQL: local observations and local rewards."""

from __future__ import annotations

from pettingzoo.utils.wrappers import BaseParallelWrapper


class LocalScheme(BaseParallelWrapper):
    """Passes the environment through unchanged; names the scheme in the wrapper stack."""

    scheme = "idql"
