"""Checks of the values of an experiment plan.

Every refusal is one line naming the table, the key, the value as written and what to write
instead, like the checks of the training configurations (:mod:`sb3_tsc.errors`); these also
check the entries of lists and of per-scale tables, which the plan has many of.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Mapping
from dataclasses import MISSING, fields
from types import MappingProxyType
from typing import Any, Callable

from sb3_tsc.errors import ConfigError, reject_unknown_keys

SEE = "see experiments/configs/reproduce.toml"
MAX_SEED = 2**32 - 1
SEED_CHOICES = ("first", "all")


def shown(value: Any) -> str:
    """``value`` as it is written in TOML (so a quoted number shows its quotes)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(shown(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {shown(v)}" for k, v in value.items()) + " }"
    return repr(value)


def set_fields(obj: Any, **values: Any) -> None:
    """Set fields of a frozen dataclass while it checks itself (its values, normalised)."""
    for name, value in values.items():
        object.__setattr__(obj, name, value)


def frozen(mapping: Mapping[str, Any]) -> Mapping[str, Any]:
    """A read-only copy of ``mapping`` (the plan is never changed in place)."""
    return MappingProxyType(dict(mapping))


def _not_number(value: Any, minimum: float, strict: bool) -> str | None:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return "is text, not a number" if isinstance(value, str) else "is not a number"
    if not math.isfinite(value):
        return "is not a finite number"
    if value < minimum or (strict and value == minimum):
        return f"is not {'above' if strict else 'at least'} {minimum:g}"
    return None


def _not_whole(value: Any, minimum: int, maximum: int | None = None) -> str | None:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        return "is text, not a whole number" if isinstance(value, str) else "is not a whole number"
    if value < minimum:
        return f"is below {minimum}"
    if maximum is not None and value > maximum:
        return f"is above {maximum}"
    return None


def number(value: Any, where: str, key: str, example: Any, minimum: float = 0.0, strict: bool = True) -> float:
    """A finite number above ``minimum`` (or at least it, with ``strict=False``), as a float.

    Parameters
    ----------
    value, where, key:
        The value, its table (``[scales.quick]``) and its key.
    example:
        A good value, shown in the message.
    """
    problem = _not_number(value, minimum, strict)
    if problem:
        raise ConfigError(f"{where} {key} = {shown(value)} {problem}; write e.g. {key} = {shown(example)}")
    return float(value)


def whole(value: Any, where: str, key: str, example: Any, minimum: int = 1) -> int:
    """A whole number of at least ``minimum`` (parameters as :func:`number`)."""
    problem = _not_whole(value, minimum)
    if problem:
        raise ConfigError(f"{where} {key} = {shown(value)} {problem}; write e.g. {key} = {shown(example)}")
    return int(value)


def text(value: Any, where: str, key: str, example: str, allowed: tuple[str, ...] | None = None) -> str:
    """Non-empty text; with ``allowed``, one of those names (parameters as :func:`number`)."""
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{where} {key} = {shown(value)} is not a name; write e.g. {key} = {shown(example)}")
    if allowed is not None and value not in allowed:
        raise ConfigError(f"{where} {key} = {shown(value)} is unknown; choose one of {', '.join(allowed)}")
    return value


def entries(value: Any, where: str, key: str, example: Any, problem: Callable[[Any], str | None], empty_ok: bool = True) -> tuple[Any, ...]:
    """A list whose every entry passes ``problem`` (which names what is wrong with one, or None)."""
    if isinstance(value, (str, Mapping)) or not isinstance(value, (list, tuple)):
        raise ConfigError(f"{where} {key} = {shown(value)} is not a list; write e.g. {key} = {shown(example)}")
    if not value and not empty_ok:
        raise ConfigError(f"{where} {key} = [] is empty; write e.g. {key} = {shown(example)}")
    for entry in value:
        wrong = problem(entry)
        if wrong:
            raise ConfigError(f"{where} {key} = {shown(value)}: {shown(entry)} {wrong}; write e.g. {key} = {shown(example)}")
    return tuple(value)


def numbers_list(value: Any, where: str, key: str, example: Any, minimum: float = 0.0, strict: bool = True) -> tuple[float, ...]:
    """A list of finite numbers above ``minimum`` (or at least it), as floats."""
    return tuple(float(v) for v in entries(value, where, key, example, lambda v: _not_number(v, minimum, strict)))


def seeds(value: Any, where: str, key: str = "seeds", example: Any = (0, 1, 2), empty_ok: bool = False) -> tuple[int, ...]:
    """A list of distinct seeds (whole numbers 0 .. 2**32 - 1)."""
    got = entries(value, where, key, example, lambda v: _not_whole(v, 0, MAX_SEED), empty_ok=empty_ok)
    repeated = sorted({s for s in got if got.count(s) > 1})
    if repeated:
        raise ConfigError(f"{where} {key} = {shown(value)} repeats {', '.join(map(str, repeated))}; give each seed once")
    return tuple(int(s) for s in got)


def names(value: Any, where: str, key: str, noun: str, allowed: tuple[str, ...] | None = None, example: Any = None) -> tuple[str, ...]:
    """A list of names (of ``noun``: controllers, schemes, ...), each one of ``allowed`` if given."""

    def problem(v: Any) -> str | None:
        if not isinstance(v, str) or not v.strip():
            return f"is not the name of a {noun}"
        if allowed is not None and v not in allowed:
            return f"is not a known {noun} (known: {', '.join(allowed)})"
        return None

    return entries(value, where, key, example if example is not None else list((allowed or ("tuned",))[:2]), problem)


def seed_choice(value: Any, where: str) -> str:
    """Which of the scale's seeds an experiment runs: ``first`` or ``all``."""
    if value not in SEED_CHOICES:
        raise ConfigError(f'{where} seeds = {shown(value)} is not a choice of the scale\'s seeds; write seeds = "all" or seeds = "first"')
    return value


def per_scale(value: Any, where: str, key: str, check: Callable[[Any, str, str], Any]) -> Any:
    """One value for every scale, or a table of values by scale name (each passing ``check``)."""
    if isinstance(value, Mapping):
        return frozen({name: check(v, where, f"{key}.{name}") for name, v in value.items()})
    return check(value, where, key)


def at_scale(value: Any, scale_name: str, where: str, key: str, fallback: Any = MISSING) -> Any:
    """The value of a :func:`per_scale` setting at ``scale_name`` (``fallback`` if its table has none)."""
    if not isinstance(value, Mapping):
        return value
    if scale_name in value:
        return value[scale_name]
    if fallback is MISSING:
        raise ConfigError(f"{where} {key} names no value for scale '{scale_name}'; add {scale_name} = ... to it")
    return fallback


def from_table(cls: type, data: Any, where: str, **given: Any) -> Any:
    """``cls`` built from a plan table: unknown keys and missing required keys are refused.

    Parameters
    ----------
    cls:
        A dataclass whose fields are the table's keys (those in ``given`` are not).
    data:
        The table as read from the plan.
    where:
        The table's name in messages, e.g. ``[scales.quick]``.
    given:
        Fields set by the plan's structure rather than the table (e.g. a scale's name).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where} = {shown(data)} is not a table; write {where} with its keys ({SEE})")
    keys = [f.name for f in fields(cls) if f.name not in given]
    reject_unknown_keys(keys, data, where)
    missing = [f.name for f in fields(cls) if f.name in keys and f.name not in data and f.default is MISSING and f.default_factory is MISSING]
    if missing:
        raise ConfigError(f"{where} has no {', '.join(missing)}; add {'it' if len(missing) == 1 else 'them'} ({SEE})")
    return cls(**given, **data)
