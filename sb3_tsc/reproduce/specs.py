"""What a run set is made of: a scale (episode lengths, episodes, training and test seeds) and its runs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.checks import number, seeds, shown, text, whole
from sb3_tsc.runner.config import TrainConfig


def validation_seed(seed: int) -> int:
    """The seed of the validation episodes (train demand) of a training run with ``seed``."""
    return TrainConfig(seed=seed).validation_seed


@dataclass(frozen=True)
class Scale:
    """Episode lengths, episode count and seeds of a scale (a ``[scales.<name>]`` table).

    Parameters
    ----------
    name:
        The scale's name (``--scale``).
    train_episode_s, train_episodes:
        Length and number of the training episodes (train demand).
    eval_episode_s:
        Length of the evaluation episodes (test demand).
    seeds:
        The training seeds every experiment runs (``seeds = "all"``), or the first of (``"first"``).
    test_seeds:
        The SUMO seeds of the test episodes: the k-th training seed is tested on the k-th, and
        every controller of a section runs the same ones, so rows pair by test seed. A plan file
        must give them; the plan keeps them apart from every other seed it uses.
    """

    name: str
    train_episode_s: float
    train_episodes: int
    eval_episode_s: float
    seeds: tuple[int, ...]
    test_seeds: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        where = f"[scales.{self.name}]"
        text(self.name, "[scales]", "name", "quick")
        # floats, as the runs' parameters always hold them (600 and 600.0 are one setting)
        object.__setattr__(self, "train_episode_s", number(self.train_episode_s, where, "train_episode_s", 600.0))
        object.__setattr__(self, "train_episodes", whole(self.train_episodes, where, "train_episodes", 2))
        object.__setattr__(self, "eval_episode_s", number(self.eval_episode_s, where, "eval_episode_s", 600.0))
        object.__setattr__(self, "seeds", seeds(self.seeds, where))
        object.__setattr__(self, "test_seeds", seeds(self.test_seeds, where, "test_seeds", [7001, 7002, 7003], empty_ok=True))

    def pairs(self, first: bool = False) -> tuple[tuple[int, int], ...]:
        """(training seed, test seed) of every training seed: the k-th tested on the k-th test seed.

        Parameters
        ----------
        first:
            Of the first training seed only (a section with ``seeds = "first"``).
        """
        if len(self.test_seeds) < len(self.seeds):
            have = shown(list(self.test_seeds))
            raise ConfigError(
                f"[scales.{self.name}] test_seeds = {have} has {len(self.test_seeds)} seed(s) for {len(self.seeds)} training seed(s); "
                f"give one test seed per training seed, e.g. test_seeds = {shown(self.more_test_seeds())}"
            )
        pairs = tuple(zip(self.seeds, self.test_seeds))
        return pairs[:1] if first else pairs

    def more_test_seeds(self) -> list[int]:
        """The test seeds, with fresh ones after them up to one per training seed (an example for a message)."""
        missing = len(self.seeds) - len(self.test_seeds)
        taken = {*self.seeds, *self.test_seeds}
        return [*self.test_seeds, *fresh_seeds(missing, taken, max(self.test_seeds, default=7000) + 1)]

    def describe(self, training: bool = True) -> str:
        """The scale in words (``training``: with its training episodes, for run sets that train)."""
        trained = f"{self.train_episodes} training episodes of {self.train_episode_s:g} s (train demand), " if training else ""
        listed = f"seeds [{', '.join(str(s) for s in self.seeds)}]"
        if self.test_seeds:
            listed = f"training {listed}, test seeds [{', '.join(str(s) for s in self.test_seeds)}]"
        return f"scale '{self.name}': {trained}evaluation episodes of {self.eval_episode_s:g} s (test demand), {listed}"


def fresh_seeds(count: int, taken: set[int], start: int = 7001) -> list[int]:
    """Seeds for the example of a message.

    Parameters
    ----------
    count:
        How many.
    taken:
        Seeds they may not be.
    start:
        The first seed tried; the others follow it.
    """
    found: list[int] = []
    seed = start
    while len(found) < count:
        if seed not in taken:
            found.append(seed)
        seed += 1
    return found


@dataclass(frozen=True)
class RunSpec:
    """One run of an experiment.

    ``key`` is its folder relative to the results root; ``kind`` is ``train`` (a training run),
    ``evaluate`` (greedy evaluation of the training run ``params['checkpoint']``), ``controller``
    (a rule-based controller), ``fine-tune`` (policies of ``params['checkpoint']`` fine-tuned
    for a "real" scenario, :mod:`sb3_tsc.reproduce.sim2real`) or ``network`` (a network and its random trips made with SUMO's
    tools); ``needs`` lists the keys that must finish first.
    """

    key: str
    kind: str
    params: dict[str, Any] = field(hash=False)
    needs: tuple[str, ...] = ()
