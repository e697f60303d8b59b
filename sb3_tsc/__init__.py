"""sb3-tsc: decentralized multi-agent reinforcement learning of traffic signals on SUMO.

Importing the package needs no SUMO installation path or environment variable: SUMO's binaries
are located on first use (from the ``eclipse-sumo`` wheel, ``SUMO_HOME`` or ``PATH``).
"""

__version__ = "0.1.0"
