"""Running episodes: rule-based controllers, trained learners, and training in lockstep."""

from sb3_tsc.runner.evaluate import evaluate_checkpoint, evaluate_controller, prepare_out_dir, run_episode

__all__ = ["evaluate_checkpoint", "evaluate_controller", "prepare_out_dir", "run_episode"]
