"""`python -m drape_dask survey|study|plan [drape options] [runner options]`.

Every option this runner does not know is handed to `drape survey`, `drape study` or `drape
plan` (for the plan and the merge), e.g. `--seeds 100 --scenario magma_chamber -o results`, or
`MAP --line X0,Y0:X1,Y1 --check --seeds 20 --detail-rms 2 -o DIR` for a plan's closed-loop
check.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .core import DrapeError, Options, check_options, find_drape, run, start_plan


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m drape_dask", allow_abbrev=False,
        description="Run a drape survey, study or plan check on a Dask cluster: plan, run "
                    "chunks of tasks, merge. Unknown options go to drape.")
    sub = p.add_subparsers(dest="command", required=True)
    for name, what in (("survey", "drape survey"), ("study", "drape study"),
                       ("plan", "drape plan MAP --check's flights")):
        add_options(sub.add_parser(name, allow_abbrev=False,
                                   help=f"{what} on Dask (unknown options go to "
                                        f"`drape {name}`)"))
    return p


def add_options(s: argparse.ArgumentParser) -> None:
    s.add_argument("--drape", help="drape binary for the plan and the merge "
                                   "(default: $DRAPE_BIN, else drape on PATH)")
    s.add_argument("--scheduler", help="address of a running Dask scheduler "
                                       "(default: a LocalCluster on this machine)")
    s.add_argument("--scheduler-file", help="scheduler file of a running Dask scheduler")
    s.add_argument("--workers", type=int, default=2,
                   help="LocalCluster workers (default 2)")
    s.add_argument("--worker-processes", action="store_true",
                   help="LocalCluster workers as processes of their own (default: threads of "
                        "this process; each worker's runs are in its own drape child either "
                        "way)")
    s.add_argument("--chunk", type=int, default=4, help="runs per Dask task (default 4)")
    s.add_argument("--retries", type=int, default=3,
                   help="retries of a failed chunk (default 3)")
    s.add_argument("--threads", type=int, default=1,
                   help="runs at once per chunk (drape task --threads; default 1)")
    s.add_argument("--work", default="drape_dask_work",
                   help="directory of tasks.jsonl and part/ (default drape_dask_work)")
    s.add_argument("--plan", dest="plan_file",
                   help="use this task file instead of planning (e.g. resubmit)")
    s.add_argument("--partial", action="store_true",
                   help="merge even if chunks failed (summary.md names the missing runs; "
                        "not for plan, whose check merges every run)")
    s.add_argument("--resume", action="store_true",
                   help="skip tasks whose per-run file is already in WORK/part")
    s.add_argument("--worker-drape", help="drape binary on the workers (default: --drape)")
    s.add_argument("--worker-fmu-dir", action="append", default=[],
                   help="FMU directory on the workers (repeatable)")
    s.add_argument("--worker-system", help="system file on the workers (default: the planned one)")
    s.add_argument("--scratch", help="workers' temporary directory (default: the system's)")
    s.add_argument("--no-serve", dest="serve", action="store_false",
                   help="one `drape task` process per chunk instead of one `drape task "
                        "--serve` per worker thread for all its chunks")


#: Dask settings for the LocalCluster this runner starts. Its workers only hand lines to a drape
#: child and wait, so the worker-side sampling made for Python workloads is switched off or
#: slowed: the statistical profiler (every 10 ms by default), the event-loop tick check
#: (20 ms), the memory monitor (100 ms) and the system monitor (500 ms). Together they took
#: about a tenth of a core while the default survey ran (docs/scale-out.md).
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
}


def main(argv: list[str] | None = None) -> int:
    args, survey_args = parser().parse_known_args(argv)
    try:
        drape = find_drape(args.drape)
        opt = Options(drape=drape, survey_args=survey_args, work=Path(args.work),
                      chunk=args.chunk, retries=args.retries, worker_drape=args.worker_drape,
                      worker_fmu_dirs=args.worker_fmu_dir, worker_system=args.worker_system,
                      threads=args.threads,
                      plan_file=Path(args.plan_file) if args.plan_file else None,
                      partial=args.partial, resume=args.resume,
                      scratch=args.scratch, command=args.command,
                      serve=args.serve)
        check_options(opt)
        # The plan runs while Dask is imported and the cluster starts.
        planning = None if opt.plan_file else start_plan(
            drape, survey_args, opt.work / "tasks.jsonl", args.command)
        import dask
        from distributed import Client, LocalCluster

        if args.scheduler or args.scheduler_file:
            client = Client(args.scheduler, scheduler_file=args.scheduler_file)
            cluster = None
        else:
            # Our own cluster, so our own settings (a running scheduler keeps its own).
            dask.config.set(LOCAL_CLUSTER_CONFIG)
            cluster = LocalCluster(n_workers=args.workers, threads_per_worker=args.threads,
                                   processes=args.worker_processes, dashboard_address=None)
            client = Client(cluster)
        closed = []

        def release() -> None:
            # The chunks are done and drape merges: shut the cluster down meanwhile.
            if not closed:
                closed.append(True)
                client.close()
                if cluster is not None:
                    cluster.close()

        try:
            merged = run(client, opt, planning=planning, release=release)
        finally:
            release()
    except (DrapeError, ValueError, OSError) as e:
        print(f"drape_dask: error: {e}", file=sys.stderr)
        return 1
    sys.stderr.write(merged.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
