"""``[sim2real]`` of the plan: the chapter-6 experiment (:mod:`sb3_tsc.reproduce.sim2real`).

Its reality, randomisation and fine-tuning tables are checked by the classes that use them, and
kept as written: the runs' parameters carry them so.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from sb3_tsc.errors import ConfigError, reject_unknown_keys
from sb3_tsc.reproduce.checks import at_scale, frozen, names, number, per_scale, set_fields, shown, text, whole
from sb3_tsc.reproduce.sections import Section, config_name, controllers
from sb3_tsc.reproduce.specs import Scale
from sb3_tsc.runner.sim_to_real import METHODS, FineTuneConfig
from sb3_tsc.scenario.randomisation import RealityRanges
from sb3_tsc.scenario.reality import RealityConfig
from sb3_tsc.wrappers import SCHEMES

# set per run by the experiment (method, seed) or in [sim2real] itself (the budgets)
NOT_FINE_TUNE = ("method", "seed", "real_episodes", "sim_episodes")


@dataclass(frozen=True, kw_only=True)
class Sim2RealPlan(Section):
    """``[sim2real]``: PPO agents trained in simulation, moved to a "real" grid.

    Parameters
    ----------
    config, scheme:
        The PPO agents' training configuration and scheme.
    real_episode_s:
        Length of one "real" episode, one for all scales or a table by scale.
    real_episodes, sim_episodes:
        R, the real episodes each fine-tuning method may use; N, simulated episodes per round.
    controllers:
        Rule-based controllers run in simulation and in "real".
    reality:
        The stand-in for the real grid (settings of a ``RealityConfig``).
    randomise:
        Domain randomisation ranges (settings of ``RealityRanges``).
    train_episodes:
        Training episodes, one for all scales or a table by scale (default: the scale's).
    methods:
        The fine-tuning methods.
    fine_tune:
        Further settings of every fine-tuning (``FineTuneConfig``).
    """

    TABLE: ClassVar[str] = "[sim2real]"
    config: str
    scheme: str
    real_episode_s: float | Mapping[str, float]
    real_episodes: int
    sim_episodes: int
    controllers: tuple[str, ...]
    reality: Mapping[str, Any]
    randomise: Mapping[str, Any]
    train_episodes: int | Mapping[str, int] | None = None
    methods: tuple[str, ...] = METHODS
    fine_tune: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        super().__post_init__()
        w = self.TABLE
        set_fields(
            self,
            config=config_name(self.config, w, "config"),
            scheme=text(self.scheme, w, "scheme", "idql", SCHEMES),
            real_episode_s=per_scale(self.real_episode_s, w, "real_episode_s", lambda v, t, k: number(v, t, k, 3600.0)),
            real_episodes=whole(self.real_episodes, w, "real_episodes", 3, minimum=0),
            sim_episodes=whole(self.sim_episodes, w, "sim_episodes", 2),
            controllers=controllers(self.controllers, w),
            methods=names(self.methods, w, "methods", "fine-tuning method", METHODS, list(METHODS)),
        )
        if self.train_episodes is not None:
            set_fields(self, train_episodes=per_scale(self.train_episodes, w, "train_episodes", lambda v, t, k: whole(v, t, k, 24)))
        set_fields(self, reality=_checked(self.reality, "[sim2real.reality]", RealityConfig.from_dict))
        set_fields(self, randomise=_checked(self.randomise, "[sim2real.randomise]", RealityRanges.from_dict))
        taken = sorted(set(self.fine_tune) & set(NOT_FINE_TUNE)) if isinstance(self.fine_tune, Mapping) else []
        if taken:
            raise ConfigError(f"[sim2real.fine_tune] cannot set {', '.join(taken)}: each run sets its method and seed, and [sim2real] the episode budgets; drop it")
        set_fields(self, fine_tune=_checked(self.fine_tune, "[sim2real.fine_tune]", self._fine_tune_config))

    def _fine_tune_config(self, settings: dict[str, Any]) -> FineTuneConfig:
        """The fine-tuning these settings give (to check them: each run sets its method and seed)."""
        reject_unknown_keys([f.name for f in fields(FineTuneConfig) if f.name not in NOT_FINE_TUNE], settings, "[sim2real.fine_tune]")
        return FineTuneConfig(**settings, **self.tuning_budget())

    def tuning_budget(self) -> dict[str, int]:
        """The episodes every fine-tuning may use (R real, N simulated per round)."""
        return {"real_episodes": self.real_episodes, "sim_episodes": self.sim_episodes}

    def train_episodes_at(self, scale: Scale) -> int:
        """Training episodes of the PPO agents at ``scale``."""
        if self.train_episodes is None:
            return scale.train_episodes
        return int(at_scale(self.train_episodes, scale.name, self.TABLE, "train_episodes"))

    def real_episode_s_at(self, scale: Scale) -> float:
        """Length of a "real" episode at ``scale``."""
        return float(at_scale(self.real_episode_s, scale.name, self.TABLE, "real_episode_s"))


def _checked(table: Any, where: str, build: Any) -> Mapping[str, Any]:
    """``table`` as given (the runs' parameters carry it as written), read-only, once ``build``
    (the class that uses it) accepts it."""
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where} = {shown(table)} is not a table; write {where} with its settings (see experiments/configs/reproduce.toml)")
    try:
        build(dict(table))
    except ConfigError as exc:  # the class's own message, told where in the plan
        message = str(exc)
        raise ConfigError(message if where in message else f"{where}: {message}") from None
    return frozen(table)
