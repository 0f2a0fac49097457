"""Run drape surveys on a Dask cluster (docs/scale-out.md)."""
from .core import (DrapeError, Options, Planning, Progress, find_drape, plan, read_tasks, run,
                   run_chunk, start_plan)

__all__ = ["DrapeError", "Options", "Planning", "Progress", "find_drape", "plan", "read_tasks", "run",
           "run_chunk", "start_plan"]
