"""Learners: SB3 DQN subclassed for n-step Double DQN with prioritized replay (thesis Algorithm 7),
and SB3's PPO fed one transition per decision of the agent.

Names are loaded on first use, so that reading a configuration (:mod:`sb3_tsc.learners.config`)
does not import torch and Stable-Baselines3.
"""

from __future__ import annotations

from sb3_tsc.lazy import lazy_attributes

_WHERE = {
    "epsilon_greedy": "acting",
    "SharedGreedy": "acting",
    "BatchedGreedy": "batched",
    "train_together": "batched_update",
    "SumTree": "sum_tree",
    "PrioritizedNStepReplayBuffer": "buffers",
    "SharedPrioritizedBuffer": "buffers",
    "ExplorationConfig": "config",
    "LearnerConfig": "config",
    "PERConfig": "config",
    "PPOConfig": "config",
    "LockstepPPO": "on_policy",
    "PolicyActing": "on_policy",
    "evaluation_acting": "on_policy",
    "draw_action": "on_policy",
    "make_ppo": "on_policy",
    "DecisionRolloutBuffer": "rollouts",
    "DecisionStream": "rollouts",
    "PrioritizedDQN": "dqn",
    "LockstepLearner": "lockstep",
    "SpacesOnlyEnv": "lockstep",
    "make_learner": "lockstep",
    "DropoutMlpExtractor": "policies",
    "thesis_policy_kwargs": "policies",
}
__all__ = list(_WHERE)


__getattr__ = lazy_attributes(__name__, _WHERE)
