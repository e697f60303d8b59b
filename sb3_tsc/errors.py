"""Exceptions raised for bad user input.

Every message names the problem and how to fix it, in one line, so the CLI can print it
as is and exit with code 2.
"""


class ConfigError(ValueError):
    """A setting, file or name given by the user is invalid."""


class ScenarioError(ConfigError):
    """A network, route or configuration file cannot be used."""


class EpisodeError(RuntimeError):
    """The environment was used out of order (e.g. stepped after the episode ended)."""


def reject_unknown_keys(known, data, where: str) -> None:
    """Raise ``ConfigError`` naming every key of ``data`` that is not in ``known``."""
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"unknown {where} setting(s) {', '.join(unknown)}; valid: {', '.join(sorted(known))}")
