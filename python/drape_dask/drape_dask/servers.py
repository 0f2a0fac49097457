"""`drape task - --serve` children kept on a Dask worker, so that a chunk pays no drape
start (process, FMU unpacking, hashing and loading): a worker plugin holds them."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import Sequence

from distributed import get_worker
from distributed.diagnostics.plugin import WorkerPlugin

from ._common import DrapeError, _child_env, _die_with_parent, run_file_name


class _Server:
    """One `drape task - --serve` child: a batch of lines in, one JSON answer line out."""

    def __init__(self, cmd: list[str], scratch: str | None):
        self.out = tempfile.mkdtemp(prefix="drape-serve-", dir=scratch)
        self.cmd = [self.out if a == "{out}" else a for a in cmd] + ["--serve"]
        self.log = tempfile.TemporaryFile(dir=scratch)  # stderr, read when drape fails
        preexec = _die_with_parent if sys.platform.startswith("linux") else None
        self.proc = subprocess.Popen(self.cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self.log, text=True, preexec_fn=preexec,
                                     env=_child_env())

    def run(self, lines: Sequence[str]) -> dict[str, bytes]:
        try:
            self.proc.stdin.write("\n".join(lines) + "\n\n")
            self.proc.stdin.flush()
            answer = self.proc.stdout.readline()
        except OSError:  # a broken pipe: drape died
            answer = ""
        if not answer:
            self.close()
            self.log.seek(0)
            err = self.log.read().decode(errors="replace").strip()
            raise DrapeError(f"drape task --serve exited {self.proc.returncode}: {err}")
        reply = json.loads(answer)
        if "error" in reply:
            raise DrapeError(f"drape task: {reply['error']}")
        files = {}
        for name in reply["files"]:
            p = Path(self.out) / run_file_name(name)
            files[name] = p.read_bytes()
            p.unlink()
        return files

    def close(self) -> None:
        if self.proc.stdin:
            try:
                self.proc.stdin.close()
            except OSError:
                pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.log.close()
        shutil.rmtree(self.out, ignore_errors=True)


class DrapeServers(WorkerPlugin):
    """A Dask worker plugin: the worker's idle `drape task --serve` children, by command.
    A chunk takes one (or starts one), and gives it back when its batch went well; a failed
    one is closed, so the retry starts afresh. Register with `client.register_plugin`."""

    name = "drape-task-servers"

    def setup(self, worker=None) -> None:
        self.lock = threading.Lock()
        self.idle: dict[tuple, list[_Server]] = {}

    def teardown(self, worker=None) -> None:
        with self.lock:
            servers = [s for v in self.idle.values() for s in v]
            self.idle = {}
        for s in servers:
            s.close()

    def run(self, cmd: list[str], lines: Sequence[str], scratch: str | None) -> dict[str, bytes]:
        key = (tuple(cmd), scratch)
        with self.lock:
            pool = self.idle.get(key) or []
            server = pool.pop() if pool else None
        server = server or _Server(cmd, scratch)
        try:
            files = server.run(lines)
        except BaseException:
            server.close()
            raise
        with self.lock:
            self.idle.setdefault(key, []).append(server)
        return files


def worker_servers() -> DrapeServers | None:
    """This worker's DrapeServers plugin, if it has one (None outside a Dask worker)."""
    try:
        return get_worker().plugins.get(DrapeServers.name)
    except ValueError:
        return None
