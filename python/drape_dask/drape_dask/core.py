"""Plan with drape, run chunks of tasks on Dask workers, merge with drape.

drape does the work: `drape survey … --plan` lists the runs, `drape task` runs some of them,
`drape survey … --merge` writes the same summary as a local survey (`drape study`, and `drape
plan MAP … --check` for a plan's closed-loop check, the same way). This module only hands
chunks of task lines to a `dask.distributed.Client` and brings the per-run files back.

The task lines travel to the workers through Dask and the per-run files come back the same
way, so no shared filesystem is needed: a worker needs only the drape binary, the FMUs and
the system file (docs/scale-out.md).
"""
from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

from ._common import _ID, DrapeError, _child_env, _die_with_parent, run_file_name


def find_drape(path: str | os.PathLike | None = None) -> str:
    """The drape binary: `path`, else $DRAPE_BIN, else `drape` on PATH."""
    p = path or os.environ.get("DRAPE_BIN") or shutil.which("drape")
    if not p:
        raise DrapeError("no drape binary: pass --drape PATH, set DRAPE_BIN or put drape on PATH")
    return str(p)


def _drape(cmd: Sequence[str], **kw) -> subprocess.CompletedProcess:
    r = subprocess.run(list(cmd), capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise DrapeError(f"{' '.join(cmd[:2])} exited {r.returncode}: {r.stderr.strip()}")
    return r


def plan(drape: str, survey_args: Sequence[str], tasks: Path, command: str = "survey") -> list[str]:
    """`drape survey|study|plan <survey_args> --plan tasks`; returns the task lines."""
    return start_plan(drape, survey_args, tasks, command).lines()


class Planning:
    """`drape survey|study|plan … --plan` running in the background (the runner starts it before
    the cluster, so the two overlap); `lines()` waits for it."""

    def __init__(self, cmd: list[str], tasks: Path):
        self.cmd, self.tasks = cmd, Path(tasks)
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True)

    def lines(self) -> list[str]:
        _, err = self.proc.communicate()
        if self.proc.returncode != 0:
            raise DrapeError(f"{' '.join(self.cmd[:2])} exited {self.proc.returncode}: "
                             f"{err.strip()}")
        return read_tasks(self.tasks)


def start_plan(drape: str, survey_args: Sequence[str], tasks: Path,
               command: str = "survey") -> Planning:
    """Start `drape survey|study|plan <survey_args> --plan tasks` without waiting for it."""
    Path(tasks).parent.mkdir(parents=True, exist_ok=True)
    return Planning([drape, command, *survey_args, "--plan", str(tasks)], tasks)


#: Task files larger than this are refused (drape's own limit, 1 GiB).
MAX_TASK_FILE = 1 << 30


def read_tasks(tasks: Path) -> list[str]:
    """The non-blank lines of a task file (each one JSON task). What the path names must be a
    regular file (a FIFO or a device is refused before it is opened) of at most 1 GiB."""
    try:
        st = os.stat(tasks)
    except OSError as e:
        raise DrapeError(f"{tasks}: {e.strerror}") from e
    if not stat.S_ISREG(st.st_mode):
        raise DrapeError(f"{tasks}: not a regular file (a FIFO, a device or a directory): "
                         "refused as a task file before it was opened")
    if st.st_size > MAX_TASK_FILE:
        raise DrapeError(f"{tasks}: {st.st_size} bytes, more than the {MAX_TASK_FILE} allowed "
                         "for a task file")
    return [l for l in Path(tasks).read_text().splitlines() if l.strip()]


def task_id(line: str) -> str:
    """The id of a task line, refused unless it is a plain file name (as drape refuses it)."""
    try:
        t = json.loads(line)
        tid, index = t["id"], t.get("index")
    except (ValueError, KeyError, TypeError) as e:
        raise DrapeError(f"not a drape task line ({e}): {line[:200]}") from e
    if not isinstance(tid, str) or not _ID.fullmatch(tid):
        raise DrapeError(f"task at index {index}: id {tid!r} is not a plain file name (ASCII "
                         "letters, digits, `-` and `_`, at most 200 bytes); its per-run file "
                         "would not be inside the part directory")
    return tid


def _task_cmd(drape: str, out: str, fmu_dirs: Sequence[str], system: str | None,
              threads: int) -> list[str]:
    cmd = [drape, "task", "-", "-o", out, "--quiet", "--threads", str(threads)]
    for d in fmu_dirs:
        cmd += ["--fmu-dir", str(d)]
    if system:
        cmd += ["--system", str(system)]
    return cmd


def run_chunk(drape: str, lines: Sequence[str], fmu_dirs: Sequence[str] = (),
              system: str | None = None, threads: int = 1,
              scratch: str | None = None) -> dict[str, bytes]:
    """On a worker: run these task lines and return the per-run files (name → bytes). Raises
    DrapeError (Dask then retries the chunk) if drape fails. On a worker with the
    `DrapeServers` plugin the lines go to a `drape task - --serve` kept running there (FMUs
    loaded once per worker); elsewhere to a `drape task - -o <tmp>` of their own."""
    from .servers import worker_servers

    servers = worker_servers()
    if servers is not None:
        return servers.run(_task_cmd(drape, "{out}", fmu_dirs, system, threads), lines, scratch)
    out = tempfile.mkdtemp(prefix="drape-task-", dir=scratch)
    try:
        preexec = _die_with_parent if sys.platform.startswith("linux") else None
        _drape(_task_cmd(drape, out, fmu_dirs, system, threads),
               input="\n".join(lines) + "\n", preexec_fn=preexec, env=_child_env())
        return {run_file_name(p.name): p.read_bytes() for p in sorted(Path(out).glob("*.json"))}
    finally:
        shutil.rmtree(out, ignore_errors=True)


def write_atomic(path: Path, data: bytes) -> None:
    """Write beside `path` and rename into place: a duplicate result only rewrites the file."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@dataclass
class Progress:
    """What the progress callback is told after each finished chunk."""
    chunks_done: int
    chunks: int
    runs_done: int
    runs: int
    elapsed_s: float


def print_progress(p: Progress) -> None:
    end = "\r" if sys.stderr.isatty() and p.chunks_done < p.chunks else "\n"
    print(f"drape_dask: {p.runs_done}/{p.runs} runs ({p.chunks_done}/{p.chunks} chunks) "
          f"in {p.elapsed_s:.1f} s", end=end, file=sys.stderr, flush=True)


@dataclass
class Options:
    """How to run: the binary, the cluster and the chunking."""
    drape: str
    #: `drape survey` arguments (scenario, --seeds, --set …, -o DIR), for the plan and the merge
    #: (`drape study`'s, or `drape plan`'s `MAP --line … --check …`, with that `command`).
    survey_args: list[str]
    #: Where the plan and the per-run files go (`tasks.jsonl`, `part/`).
    work: Path
    chunk: int = 4
    retries: int = 3
    #: On the workers: the drape binary (default: `drape`), FMU dirs and the system file.
    worker_drape: str | None = None
    worker_fmu_dirs: list[str] = field(default_factory=list)
    worker_system: str | None = None
    #: Runs at once inside one chunk (`drape task --threads`); match the worker's threads.
    threads: int = 1
    #: A plan to use instead of planning (e.g. to resubmit only what is missing).
    plan_file: Path | None = None
    #: Merge even if chunks failed (`drape survey --merge --partial`).
    partial: bool = False
    #: Skip tasks whose per-run file is already in `work/part` (after a failed attempt); the
    #: merge still checks every file against the plan.
    resume: bool = False
    scratch: str | None = None
    #: `survey`, `study` or `plan`: the drape subcommand that plans and merges.
    command: str = "survey"
    #: Keep a `drape task --serve` per worker thread for all its chunks (the FMUs loaded once
    #: per worker); False starts one `drape task` per chunk.
    serve: bool = True


#: The drape subcommands that plan and merge.
COMMANDS = ("survey", "study", "plan")


def check_options(opt: Options) -> None:
    """Refuse what drape would refuse only after every chunk ran: another subcommand, or
    `partial` for a plan's check (its merge takes every run or none)."""
    if opt.command not in COMMANDS:
        raise ValueError(f"command {opt.command!r}: drape_dask runs {', '.join(COMMANDS)}")
    if opt.partial and opt.command == "plan":
        raise ValueError("--partial: drape plan --check merges every run of the check or "
                         "none; use --resume to run only what is missing")
    if opt.chunk < 1:
        raise ValueError("chunk must be at least 1")


def run(client, opt: Options,
        on_progress: Callable[[Progress], None] | None = print_progress,
        planning: Planning | None = None,
        release: Callable[[], None] | None = None) -> subprocess.CompletedProcess:
    """Plan (unless `opt.plan_file`, or `planning` already started with `start_plan`), run
    every chunk on `client`, write the per-run files to `opt.work/part`, then merge. Returns
    the merge's CompletedProcess. `release` is called once the chunks are done and the merge
    has started (e.g. to close a cluster while drape merges)."""
    started = time.monotonic()
    check_options(opt)
    opt.work.mkdir(parents=True, exist_ok=True)
    part = opt.work / "part"
    part.mkdir(exist_ok=True)
    tasks = opt.plan_file or opt.work / "tasks.jsonl"
    if opt.plan_file:
        lines = read_tasks(tasks)
    else:
        planning = planning or start_plan(opt.drape, opt.survey_args, tasks, opt.command)
        lines = planning.lines()
    # Every id is checked before anything is submitted.
    ids = [task_id(l) for l in lines]
    todo = lines
    if opt.resume:
        todo = [l for l, i in zip(lines, ids) if not (part / f"{i}.json").exists()]
    chunks = [todo[i:i + opt.chunk] for i in range(0, len(todo), opt.chunk)]
    worker_drape = opt.worker_drape or opt.drape
    if opt.serve:
        from .servers import DrapeServers

        client.register_plugin(DrapeServers())
    try:
        failures = _run_chunks(client, opt, chunks, worker_drape, part, len(todo), started,
                               on_progress)
    finally:
        if opt.serve:
            client.unregister_worker_plugin(DrapeServers.name)
    if failures and not opt.partial:
        failures.sort(key=lambda x: x[0])
        raise DrapeError(f"{len(failures)} of {len(chunks)} chunks failed after {opt.retries} "
                         f"retries; first (tasks from index {failures[0][0]}): {failures[0][1]}")
    merge = [opt.drape, opt.command, *opt.survey_args, "--merge", str(part),
             "--plan", str(tasks)]
    if opt.partial:
        merge.append("--partial")
    proc = subprocess.Popen(merge, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if release:
        release()
    out, err = proc.communicate()
    if proc.returncode != 0:
        raise DrapeError(f"{' '.join(merge[:2])} exited {proc.returncode}: {err.strip()}")
    return subprocess.CompletedProcess(merge, proc.returncode, out, err)


def _run_chunks(client, opt: Options, chunks: list[list[str]], worker_drape: str, part: Path,
                runs: int, started: float, on_progress) -> list:
    """Submit every chunk, write the per-run files as chunks finish; returns the failures."""
    from distributed import as_completed

    futures = {}
    for i, c in enumerate(chunks):
        first = json.loads(c[0])["index"]
        f = client.submit(run_chunk, worker_drape, c, opt.worker_fmu_dirs, opt.worker_system,
                          opt.threads, opt.scratch, key=f"drape-task-{first:05}-{len(c)}",
                          retries=opt.retries, pure=False)
        futures[f] = c
    done_runs, done_chunks, failures = 0, 0, []
    for f in as_completed(list(futures)):
        try:
            files = f.result()
        except Exception as e:  # noqa: BLE001 - every chunk's failure is reported below
            failures.append((json.loads(futures[f][0])["index"], e))
            continue
        for name, data in files.items():
            write_atomic(part / run_file_name(name), data)
        done_runs += len(files)
        done_chunks += 1
        if on_progress:
            on_progress(Progress(done_chunks, len(chunks), done_runs, runs,
                                 time.monotonic() - started))
    return failures
