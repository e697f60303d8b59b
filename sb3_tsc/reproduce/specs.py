"""What a run set is made of: a scale (episode lengths, episodes, seeds) and its runs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sb3_tsc.reproduce.checks import number, seeds, text, whole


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
        The seeds every experiment runs (``seeds = "all"``), or the first of (``"first"``).
    """

    name: str
    train_episode_s: float
    train_episodes: int
    eval_episode_s: float
    seeds: tuple[int, ...]

    def __post_init__(self) -> None:
        where = f"[scales.{self.name}]"
        text(self.name, "[scales]", "name", "quick")
        # floats, as the runs' parameters always hold them (600 and 600.0 are one setting)
        object.__setattr__(self, "train_episode_s", number(self.train_episode_s, where, "train_episode_s", 600.0))
        object.__setattr__(self, "train_episodes", whole(self.train_episodes, where, "train_episodes", 2))
        object.__setattr__(self, "eval_episode_s", number(self.eval_episode_s, where, "eval_episode_s", 600.0))
        object.__setattr__(self, "seeds", seeds(self.seeds, where))

    def describe(self, training: bool = True) -> str:
        """The scale in words (``training``: with its training episodes, for run sets that train)."""
        trained = f"{self.train_episodes} training episodes of {self.train_episode_s:g} s (train demand), " if training else ""
        return (
            f"scale '{self.name}': {trained}evaluation episodes of {self.eval_episode_s:g} s (test demand), "
            f"seeds [{', '.join(str(s) for s in self.seeds)}]"
        )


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
