"""Exceptions raised for bad user input.

Every message names the problem and how to fix it, in one line, so the CLI can print it
as is and exit with code 2.
"""


class ConfigError(ValueError):
    """A setting, file or name given by the user is invalid."""

    def __str__(self) -> str:  # one line, even when it quotes a value with line breaks
        return " ".join(super().__str__().split())


class ScenarioError(ConfigError):
    """A network, route or configuration file cannot be used."""


class CheckpointError(ConfigError):
    """A checkpoint or run state cannot be read or does not fit the run."""


class SumoError(ConfigError):
    """SUMO stopped with an error while running (its own message is carried along)."""


class OutputError(ConfigError):
    """An output folder or file cannot be written, or a required output is missing."""


class WorkerError(ConfigError):
    """A worker process running part of the job died or failed."""


class EpisodeError(RuntimeError):
    """The environment was used out of order (e.g. stepped after the episode ended)."""


def reject_unknown_keys(known, data, where: str) -> None:
    """Raise ``ConfigError`` naming every key of ``data`` that is not in ``known``."""
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"unknown {where} setting(s) {', '.join(unknown)}; valid: {', '.join(sorted(known))}")


def check_setting_types(config, where: str, infinite_ok: tuple[str, ...] = ()) -> None:
    """Raise ``ConfigError`` for a dataclass field declared ``int``, ``float`` or ``bool`` whose value
    is not one: strings from a TOML file (``"64"``, ``"no"``), NaN, and infinities (except the
    fields in ``infinite_ok``). Comparisons with NaN are false, so range checks alone let it pass."""
    import dataclasses
    import math
    import numbers
    import os

    for f in dataclasses.fields(config):
        kinds = {part.strip() for part in str(f.type).split("|")}
        value = getattr(config, f.name)
        if value is None and "None" in kinds:
            continue
        if any(k.endswith(("Config", "Timing")) for k in kinds):  # a nested table of settings
            # a dict is a table read from a file, built into its dataclass by the caller
            if not isinstance(value, dict) and (not dataclasses.is_dataclass(value) or isinstance(value, type)):
                raise ConfigError(f"{where} setting {f.name}={value!r} is not a table of settings; write [{f.name}] with its keys, or leave it out")
        elif any(k.startswith("dict[") for k in kinds):  # a free table, e.g. an optimizer's keyword arguments
            if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
                raise ConfigError(f"{where} setting {f.name}={value!r} is not a table; write [{f.name}] with its keys, or leave it out")
            if not _finite_throughout(value):
                raise ConfigError(f"{where} setting {f.name}={value!r} holds a value that is not a finite number; give finite numbers")
        elif "str" in kinds:
            if not isinstance(value, (str, os.PathLike)):  # a path stands for its text
                raise ConfigError(f"{where} setting {f.name}={value!r} is not text; write e.g. {f.name} = {f.default!r}")
        elif "bool" in kinds:
            if not isinstance(value, bool):
                raise ConfigError(f"{where} setting {f.name}={value!r} is not true or false; write true or false (no quotes)")
        elif any(k.startswith("tuple[") for k in kinds):
            if not isinstance(value, (tuple, list)):
                raise ConfigError(f"{where} setting {f.name}={value!r} is not a list; write e.g. {f.name} = {list(f.default) if isinstance(f.default, tuple) else []!r}")
        elif "int" in kinds and "float" not in kinds:
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise ConfigError(f"{where} setting {f.name}={value!r} is not a whole number; write e.g. {f.name} = {_example(f, 1)}")
        elif "float" in kinds:
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ConfigError(f"{where} setting {f.name}={value!r} is not a number; write e.g. {f.name} = {_example(f, 1.0)}")
            if math.isnan(value) or (math.isinf(value) and f.name not in infinite_ok):
                raise ConfigError(f"{where} setting {f.name}={value!r} is not a finite number; give a number such as {_example(f, 1.0)}")


def _finite_throughout(value) -> bool:
    """Whether no number anywhere inside ``value`` (nested tables and lists) is NaN or infinite."""
    import math

    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_finite_throughout(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_finite_throughout(v) for v in value)
    return True


def _example(f, fallback: float) -> str:
    """A value to show for the dataclass field ``f``: its default where that is a finite number, else ``fallback``."""
    import math
    import numbers

    default = f.default
    if isinstance(default, numbers.Real) and not isinstance(default, bool) and math.isfinite(default):
        return repr(default)
    return repr(fallback)
