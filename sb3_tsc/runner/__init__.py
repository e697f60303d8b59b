"""Running episodes: rule-based controllers today, learners in lockstep on top of the same loop."""

from sb3_tsc.runner.evaluate import evaluate_controller, prepare_out_dir

__all__ = ["evaluate_controller", "prepare_out_dir"]
