"""Learners: SB3 DQN subclassed for n-step Double DQN with prioritized replay (thesis Algorithm 7)."""

from sb3_tsc.learners.buffers import PrioritizedNStepReplayBuffer, SharedPrioritizedBuffer, SumTree
from sb3_tsc.learners.config import ExplorationConfig, LearnerConfig, PERConfig
from sb3_tsc.learners.dqn import PrioritizedDQN, SpacesOnlyEnv, make_learner
from sb3_tsc.learners.policies import DropoutMlpExtractor, thesis_policy_kwargs

__all__ = [
    "SumTree",
    "PrioritizedNStepReplayBuffer",
    "SharedPrioritizedBuffer",
    "ExplorationConfig",
    "LearnerConfig",
    "PERConfig",
    "PrioritizedDQN",
    "SpacesOnlyEnv",
    "make_learner",
    "DropoutMlpExtractor",
    "thesis_policy_kwargs",
]
