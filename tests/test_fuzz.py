"""Random values thrown at the configuration loaders (hypothesis): either a valid configuration
without NaN or one line naming the problem (a ConfigError), never another exception."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sb3_tsc.cli import make_parser
from sb3_tsc.cli.options import eval_config
from sb3_tsc.env import EnvConfig
from sb3_tsc.errors import ConfigError
from sb3_tsc.learners.config import LearnerConfig
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.eval_config import EvalConfig

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"

VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**40), max_value=2**40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.integers(min_value=-3, max_value=300), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


def paths(data: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = []
    for key, value in data.items():
        out.append((*prefix, key))
        if isinstance(value, dict):
            out.extend(paths(value, (*prefix, key)))
    return out


def changed(data: dict[str, Any], path: tuple[str, ...], value: Any) -> dict[str, Any]:
    copy = dict(data)
    node = copy
    for key in path[:-1]:
        node[key] = dict(node[key])
        node = node[key]
    node[path[-1]] = value
    return copy


def finite_everywhere(value: Any) -> bool:
    if isinstance(value, float):
        return not math.isnan(value)
    if isinstance(value, dict):
        return all(finite_everywhere(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(finite_everywhere(v) for v in value)
    return True


def check(cls, data: dict[str, Any]) -> None:
    try:
        config = cls.from_dict(data)
    except ConfigError as exc:
        assert str(exc) and "\n" not in str(exc), str(exc)
        return
    assert finite_everywhere(config.to_dict()), config


def fuzz(cls, default):
    base = default.to_dict()
    keys = paths(base)

    @settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(st.lists(st.tuples(st.sampled_from(keys), VALUES), min_size=1, max_size=3))
    def run(changes):
        data = base
        for path, value in changes:
            try:
                data = changed(data, path, value)
            except (KeyError, TypeError, ValueError):  # a parent replaced by a non-table earlier in this example
                return
        check(cls, data)

    return run


test_training_config_takes_any_value_or_names_it = fuzz(TrainConfig, TrainConfig())
test_evaluation_config_takes_any_value_or_names_it = fuzz(EvalConfig, EvalConfig())
test_env_config_takes_any_value_or_names_it = fuzz(EnvConfig, EnvConfig())
test_learner_config_takes_any_value_or_names_it = fuzz(LearnerConfig, LearnerConfig())


# -- the command line --------------------------------------------------------------------------

OPTIONS = [
    "--seconds", "--seed", "--demand", "--max-green-s", "--min-green-s", "--yellow-s", "--all-red-s", "--warmup-s",
    "--control-step-s", "--max-depart-delay-s", "--reading", "--demand-scale", "--rows", "--cols", "--cycle-s",
    "--controller", "--backend", "--probabilities",
]  # fmt: skip
TEXT = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1", "5", "60", "1e9", "program", "test", "train", "per_origin", "none", "traci"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**6), max_value=10**6).map(str),
    st.text(alphabet="ab1.-e ", min_size=1, max_size=5),
)




@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(OPTIONS), TEXT), min_size=1, max_size=4))
def test_evaluate_options_give_a_valid_config_or_one_line(options):
    import contextlib
    import io

    argv = ["evaluate", *[part for option, value in options for part in (option, value)]]
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        try:
            args = make_parser(CONFIGS).parse_args(argv)
        except SystemExit as exc:  # argparse: a value of the wrong form
            assert exc.code == 2 and len(stderr.getvalue().strip().splitlines()) == 1, stderr.getvalue()
            return
    try:
        config = eval_config(args)
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return
    assert finite_everywhere(config.to_dict()), config
