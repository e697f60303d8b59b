"""Reproducing thesis section 5.6: run sets, their parallel execution, tables and figures."""

from sb3_tsc.reproduce.executor import execute, execute_run, run_status
from sb3_tsc.reproduce.runsets import EXPERIMENTS, RunSpec, Scale, experiment_runs, load_plan, plan_runs, scale_from_plan

__all__ = ["EXPERIMENTS", "RunSpec", "Scale", "execute", "execute_run", "experiment_runs", "load_plan", "plan_runs", "run_status", "scale_from_plan"]
