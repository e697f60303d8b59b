"""Reproducing thesis section 5.6: the plan, its run sets, their parallel execution, tables and figures."""

from sb3_tsc.reproduce.executor import execute, execute_run, run_status
from sb3_tsc.reproduce.plan import Plan, load_plan, scale_from_plan
from sb3_tsc.reproduce.runsets import EXPERIMENTS, RunSpec, Scale, experiment_runs, plan_runs

__all__ = ["EXPERIMENTS", "Plan", "RunSpec", "Scale", "execute", "execute_run", "experiment_runs", "load_plan", "plan_runs", "run_status", "scale_from_plan"]
