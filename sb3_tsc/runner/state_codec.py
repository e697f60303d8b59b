"""A runner state as plain data: reading it back can build nothing but data.

A checkpoint's runner state is written as two files: ``runner_state.json`` (numbers, text,
lists, tables) and ``runner_state.npz`` (every array and tensor, read with
``allow_pickle=False``). Values JSON cannot hold are written as one-key tables:

* ``{"__tuple__": [...]}`` (a tuple, e.g. in Python's random state),
* ``{"__float__": "inf"}`` (an infinity or NaN, which strict JSON cannot hold),
* ``{"__array__": "a3"}`` / ``{"__tensor__": "a3"}`` / ``{"__scalar__": "a3"}`` (entry ``a3`` of the
  ``.npz``: an array, a torch tensor kept as its array, a numpy number kept as a 0-d array),
* ``{"__pairs__": [[key, value], ...]}`` (a table whose keys are not plain text),
* ``{"__space__": "Box", ...}`` / ``{"__device__": "cpu"}`` (a gymnasium space, a torch device),
* ``{"__object__": "DecisionStream", "fields": {...}}`` (a PPO rollout in progress: one of the
  classes in :data:`OBJECTS`, rebuilt by setting its fields, none of its code run).
"""

from __future__ import annotations

import io
import json
import math
from typing import Any, Callable

import gymnasium as gym
import numpy as np
import torch as th

from sb3_tsc.learners.rollouts import DecisionRolloutBuffer, DecisionStream, PendingTransition

OBJECTS: dict[str, type] = {cls.__name__: cls for cls in (DecisionStream, DecisionRolloutBuffer, PendingTransition)}
"""The only objects a runner state may hold (the rollouts of PPO agents)."""
TAGS = ("__tuple__", "__float__", "__array__", "__tensor__", "__scalar__", "__pairs__", "__space__", "__device__", "__object__")


def encode(value: Any, arrays: dict[str, np.ndarray]) -> Any:
    """``value`` as JSON-ready data; its arrays go into ``arrays`` (name -> array).

    Raises ``TypeError`` for a value of another kind (a runner must not save it).
    """

    def array_ref(tag: str, array: np.ndarray) -> dict[str, str]:
        if array.dtype.hasobject:
            raise TypeError("an array of Python objects cannot be saved as plain data")
        name = f"a{len(arrays)}"
        arrays[name] = array
        return {tag: name}

    if isinstance(value, float) and not math.isfinite(value):
        return {"__float__": repr(value)}
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (list, tuple)):
        items = [encode(v, arrays) for v in value]
        return {"__tuple__": items} if isinstance(value, tuple) else items
    if isinstance(value, dict):
        if all(isinstance(k, str) and not k.startswith("__") for k in value):
            return {k: encode(v, arrays) for k, v in value.items()}
        return {"__pairs__": [[encode(k, arrays), encode(v, arrays)] for k, v in value.items()]}
    if isinstance(value, np.ndarray):
        return array_ref("__array__", value)
    if isinstance(value, np.generic):
        return array_ref("__scalar__", np.asarray(value))
    if isinstance(value, th.Tensor):
        return array_ref("__tensor__", value.detach().cpu().numpy())
    if isinstance(value, th.device):
        return {"__device__": str(value)}
    if isinstance(value, gym.spaces.Discrete):
        return {"__space__": "Discrete", "n": int(value.n), "start": int(value.start)}
    if isinstance(value, gym.spaces.Box):
        return {"__space__": "Box", "low": encode(value.low, arrays), "high": encode(value.high, arrays), "dtype": str(value.dtype)}
    if type(value).__name__ in OBJECTS and type(value) is OBJECTS[type(value).__name__]:
        return {"__object__": type(value).__name__, "fields": encode(vars(value), arrays)}
    raise TypeError(f"a runner state cannot hold a {type(value).__name__}")


def decode(data: Any, arrays: Callable[[str], np.ndarray]) -> Any:
    """The value :func:`encode` wrote; ``arrays`` gives an array by name. Raises ``ValueError``
    (or ``KeyError`` for a missing array) for data no runner wrote."""
    if isinstance(data, list):
        return [decode(v, arrays) for v in data]
    if not isinstance(data, dict):
        return data
    tag = next((t for t in TAGS if t in data), None)
    if tag is None:
        return {k: decode(v, arrays) for k, v in data.items()}
    body = data[tag]
    if tag == "__tuple__":
        return tuple(decode(v, arrays) for v in body)
    if tag == "__float__":
        if body not in ("inf", "-inf", "nan"):
            raise ValueError(f"unknown float {body!r}")
        return float(body)
    if tag == "__array__":
        return arrays(body)
    if tag == "__scalar__":
        return arrays(body)[()]
    if tag == "__tensor__":
        return th.from_numpy(arrays(body).copy())
    if tag == "__pairs__":
        return {_hashable(decode(k, arrays)): decode(v, arrays) for k, v in body}
    if tag == "__device__":
        return th.device(str(body))
    if tag == "__space__":
        if body == "Discrete":
            return gym.spaces.Discrete(int(data["n"]), start=int(data["start"]))
        if body == "Box":
            return gym.spaces.Box(low=decode(data["low"], arrays), high=decode(data["high"], arrays), dtype=np.dtype(str(data["dtype"])))
        raise ValueError(f"unknown space {body!r}")
    cls = OBJECTS.get(str(body))
    if cls is None:
        raise ValueError(f"unknown object {body!r}")
    fields = decode(data.get("fields"), arrays)
    if not isinstance(fields, dict):
        raise ValueError(f"the fields of {body!r} are not a table")
    obj = cls.__new__(cls)  # no constructor, no __setstate__: the fields are set as they were saved
    obj.__dict__.update(fields)
    return obj


def _hashable(key: Any) -> Any:
    if isinstance(key, (list, dict)):
        raise ValueError("a table key is not a plain value")
    return key


def dump(value: Any) -> tuple[str, bytes]:
    """``value`` as (JSON text, ``.npz`` bytes)."""
    arrays: dict[str, np.ndarray] = {}
    text = json.dumps(encode(value, arrays), indent=1, allow_nan=False) + "\n"
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return text, buffer.getvalue()


def load(text: str, npz: bytes) -> Any:
    """The value :func:`dump` wrote (arrays read without unpickling)."""
    with np.load(io.BytesIO(npz), allow_pickle=False) as archive:
        return decode(json.loads(text), lambda name: archive[str(name)])
