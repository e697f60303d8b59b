"""``[resco]`` of the plan: every controller and learner on RESCO's benchmark maps
(:mod:`sb3_tsc.reproduce.resco`).

Its seeds are its own: ``test_seeds`` for the test episodes of every controller and learner,
``train_seeds`` for the trainings. A test seed is refused when a training of the section uses it,
as its seed or as its validation seed, so no choice (the best learners kept by validation) is
ever made on a test episode.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.checks import at_scale, names, number, per_scale, seeds, set_fields, shown, text, whole
from sb3_tsc.reproduce.sections import CONTROLLER_NAMES, configs
from sb3_tsc.reproduce.specs import Scale
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.scenario.benchmark_maps import RESCO_MAPS

HOUR = "hour"
"""``episode_s = "hour"``: the map's own hour (its ``.sumocfg``'s begin to end)."""
RESCO_CONTROLLERS = ("max-wave", "max-pressure-lane", "max-pressure", "sumo-static", "sumo-actuated", "fixed-time", "random")
TEST_SEEDS = (9001, 9002, 9003)
RESCO_EPISODES = 100  # RESCO's training length, for scales the plan does not name
MIN_TEST_SEEDS = 3  # fewer give no useful 95 % t-interval
SEARCH_EPISODES = 30  # per search candidate and map, for scales the plan does not name


def episode_s_entry(value: Any, where: str, key: str) -> float | str:
    """An episode length: seconds, or ``"hour"`` (the map's own)."""
    if value == HOUR:
        return HOUR
    if isinstance(value, str):
        raise ConfigError(f'{where} {key} = {shown(value)} is neither a length in s nor "hour"; write e.g. {key} = 600.0 or {key} = "hour" (the map\'s own hour)')
    return number(value, where, key, 600.0)


def _distinct(value: tuple[str, ...], where: str, key: str) -> tuple[str, ...]:
    repeated = sorted({v for v in value if value.count(v) > 1})
    if repeated:
        raise ConfigError(f"{where} {key} = {shown(list(value))} repeats {', '.join(repeated)}; give each once")
    return value


class PerScaleRuns:
    """The per-scale settings shared by ``[resco]`` and ``[resco-search]``: training episodes
    (``DEFAULT_EPISODES`` for scales not named), episode length and validation interval."""

    TABLE: ClassVar[str]
    DEFAULT_EPISODES: ClassVar[int]
    train_episodes: Any
    episode_s: Any
    validation_every: Any

    def per_scale_settings(self) -> list[tuple[str, Any]]:
        """The settings that may be tables by scale, as ``(key, value)``."""
        return [("train_episodes", self.train_episodes), ("episode_s", self.episode_s), ("validation_every", self.validation_every)]

    def train_episodes_at(self, scale: Scale) -> int:
        """Training episodes (per configuration and map) at ``scale``."""
        return int(at_scale(self.train_episodes, scale.name, self.TABLE, "train_episodes", self.DEFAULT_EPISODES))

    def episode_s_at(self, scale: Scale) -> float | str:
        """Episode length at ``scale``: seconds, or ``"hour"`` (the map's own)."""
        return at_scale(self.episode_s, scale.name, self.TABLE, "episode_s", HOUR)

    def validation_every_at(self, scale: Scale) -> int | None:
        """Validation interval at ``scale`` (None: the configuration's own)."""
        return at_scale(self.validation_every, scale.name, self.TABLE, "validation_every", None)


@dataclass(frozen=True, kw_only=True)
class RescoPlan(PerScaleRuns):
    """``[resco]``: rule-based controllers and trained learners on RESCO's maps, under each map's protocol.

    Parameters
    ----------
    maps:
        Names of :data:`~sb3_tsc.scenario.benchmark_maps.RESCO_MAPS` (default: all eight).
    controllers:
        Rule-based controllers run on every map and test seed.
    test_seeds:
        The SUMO seeds of the test episodes (at least 3; none a training's seed or validation seed).
    configs:
        Training configurations (files of the configs folder, without ``.toml``) trained on every map.
    train_seeds:
        The seeds of those trainings.
    train_episodes:
        Training episodes, one for all scales or a table by scale (scales not named: 100, RESCO's).
    episode_s:
        Length of every training, validation and test episode: a number of seconds or ``"hour"``
        (the map's own hour), one for all scales or a table by scale (scales not named: ``"hour"``).
    validation_every:
        Validate every this many training episodes, one for all scales or a table by scale
        (scales not named: the configuration's own); the test of ``best/`` needs validations.
    """

    TABLE: ClassVar[str] = "[resco]"
    DEFAULT_EPISODES: ClassVar[int] = RESCO_EPISODES
    maps: tuple[str, ...] = tuple(RESCO_MAPS)
    controllers: tuple[str, ...] = RESCO_CONTROLLERS
    test_seeds: tuple[int, ...] = TEST_SEEDS
    configs: tuple[str, ...] = ("resco-dqn",)
    train_seeds: tuple[int, ...] = (0,)
    train_episodes: int | Mapping[str, int] = RESCO_EPISODES
    episode_s: float | str | Mapping[str, float | str] = HOUR
    validation_every: int | Mapping[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        w = self.TABLE
        maps = names(self.maps, w, "maps", "benchmark map", tuple(RESCO_MAPS), ["cologne1", "grid4x4"])
        if not maps:
            raise ConfigError(f'{w} maps = [] is empty; write e.g. maps = ["cologne1", "grid4x4"] (any of {", ".join(RESCO_MAPS)})')
        chosen = names(self.controllers, w, "controllers", "controller", CONTROLLER_NAMES, ["max-wave", "max-pressure-lane"])
        set_fields(
            self,
            maps=_distinct(maps, w, "maps"),
            controllers=_distinct(chosen, w, "controllers"),
            configs=_distinct(configs(self.configs, w), w, "configs"),
            train_seeds=seeds(self.train_seeds, w, "train_seeds", [0], empty_ok=not self.configs),
            test_seeds=seeds(self.test_seeds, w, "test_seeds", list(TEST_SEEDS)),
            train_episodes=per_scale(self.train_episodes, w, "train_episodes", lambda v, t, k: whole(v, t, k, RESCO_EPISODES)),
            episode_s=per_scale(self.episode_s, w, "episode_s", episode_s_entry),
            validation_every=per_scale(self.validation_every, w, "validation_every", lambda v, t, k: whole(v, t, k, 5)),
        )
        if len(self.test_seeds) < MIN_TEST_SEEDS:
            raise ConfigError(
                f"{w} test_seeds = {shown(list(self.test_seeds))} has {len(self.test_seeds)} seed(s); give at least {MIN_TEST_SEEDS} "
                f"for a 95 % interval, e.g. test_seeds = {shown(list(TEST_SEEDS))}"
            )
        self._check_fresh_test_seeds()

    def _check_fresh_test_seeds(self) -> None:
        """Refuse a test seed that a training uses (its own seed, or the seed of its validations)."""
        used = {s: "a training seed" for s in self.train_seeds}
        used.update({TrainConfig(seed=s).validation_seed: f"the validation seed of training seed {s}" for s in self.train_seeds})
        for seed in self.test_seeds:
            if seed in used:
                raise ConfigError(
                    f"{self.TABLE} test_seeds = {shown(list(self.test_seeds))}: {seed} is {used[seed]}; "
                    f"choose test seeds no training uses, e.g. test_seeds = {shown(list(TEST_SEEDS))}"
                )

    def describe(self, scale: Scale) -> str:
        """The section at ``scale`` in words."""
        length = self.episode_s_at(scale)
        length = "the map's hour" if length == HOUR else f"{length:g} s"
        every = self.validation_every_at(scale)
        validation = "as the configuration says" if every is None else ("every episode" if every == 1 else f"every {every} episodes")
        trains = (
            f"{self.train_episodes_at(scale)} training episodes of {length} per configuration ({', '.join(self.configs)}), "
            f"training seeds [{', '.join(map(str, self.train_seeds))}], validated {validation}; "
        ) if self.configs else ""  # fmt: skip
        return f"scale '{scale.name}': per map, {trains}test episodes of {length} on test seeds [{', '.join(map(str, self.test_seeds))}]"


@dataclass(frozen=True, kw_only=True)
class RescoSearchPlan(PerScaleRuns):
    """``[resco-search]``: candidate configurations compared on a few benchmark maps, validation only.

    Parameters
    ----------
    maps:
        The search maps (names of :data:`~sb3_tsc.scenario.benchmark_maps.RESCO_MAPS`).
    candidates:
        Training configurations compared (files of the configs folder, without ``.toml``).
    reference:
        The rule-based controller each candidate's validation trip delay is divided by.
    train_seed:
        The seed of every candidate's training; its validation seed scores them all.
    train_episodes:
        Training episodes per candidate and map, one for all scales or a table by scale
        (scales not named: 30).
    episode_s:
        Length of the training and validation episodes: seconds or ``"hour"`` (the map's own),
        one for all scales or a table by scale (scales not named: ``"hour"``).
    validation_every:
        Validate every this many training episodes, one for all scales or a table by scale
        (scales not named: the candidate's own).
    """

    TABLE: ClassVar[str] = "[resco-search]"
    DEFAULT_EPISODES: ClassVar[int] = SEARCH_EPISODES
    maps: tuple[str, ...] = ("cologne3", "ingolstadt7")
    candidates: tuple[str, ...] = ("resco-dqn", "resco-ppo", "resco-dqn-shared", "resco-ppo-shared", "resco-dqn-pressure")
    reference: str = "max-wave"
    train_seed: int = 2000
    train_episodes: int | Mapping[str, int] = SEARCH_EPISODES
    episode_s: float | str | Mapping[str, float | str] = HOUR
    validation_every: int | Mapping[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        w = self.TABLE
        maps = names(self.maps, w, "maps", "benchmark map", tuple(RESCO_MAPS), ["cologne3", "ingolstadt7"])
        candidates = configs(self.candidates, w, "candidates")
        for key, value in (("maps", maps), ("candidates", candidates)):
            if not value or len(set(value)) != len(value):
                raise ConfigError(f"{w} {key} = {shown(list(value))} is empty or repeats a name; give each name once, e.g. {key} = {shown(list(getattr(RescoSearchPlan, key)))}")
        set_fields(
            self,
            maps=maps,
            candidates=candidates,
            reference=text(self.reference, w, "reference", "max-wave", CONTROLLER_NAMES),
            train_seed=whole(self.train_seed, w, "train_seed", 2000, minimum=0),
            train_episodes=per_scale(self.train_episodes, w, "train_episodes", lambda v, t, k: whole(v, t, k, SEARCH_EPISODES)),
            episode_s=per_scale(self.episode_s, w, "episode_s", episode_s_entry),
            validation_every=per_scale(self.validation_every, w, "validation_every", lambda v, t, k: whole(v, t, k, 5)),
        )

    @property
    def validation_seed(self) -> int:
        """The SUMO seed of every validation episode of the search (the training seed's)."""
        return TrainConfig(seed=self.train_seed).validation_seed

    def check_apart_from(self, test_seeds: tuple[int, ...]) -> None:
        """Refuse a search whose training or validation seed is one of ``test_seeds``."""
        for seed, what in ((self.train_seed, "train_seed"), (self.validation_seed, f"the validation seed of train_seed {self.train_seed}")):
            if seed in test_seeds:
                raise ConfigError(f"{self.TABLE} {what} is {seed}, a test seed of [resco]; choose another train_seed, e.g. train_seed = 2000")

    def describe(self, scale: Scale) -> str:
        """The search at ``scale`` in words."""
        length = self.episode_s_at(scale)
        length = "the map's hour" if length == HOUR else f"{length:g} s"
        return (
            f"scale '{scale.name}': candidates {', '.join(self.candidates)} trained {self.train_episodes_at(scale)} episodes of {length} on "
            f"{', '.join(self.maps)} (training seed {self.train_seed}), scored on validation seed {self.validation_seed} against {self.reference}"
        )
