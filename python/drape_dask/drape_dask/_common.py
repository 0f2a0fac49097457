"""What the client side (`core`) and the worker side (`servers`) of drape_dask share: the
error type and how a drape child is started and answered. A leaf module: it imports neither."""
from __future__ import annotations

import os
import re
import signal


class DrapeError(RuntimeError):
    """A drape command failed; the message carries drape's own."""


#: A task id: what drape accepts (ASCII letters, digits, `-`, `_`; at most 200 bytes), so
#: that its per-run file `<id>.json` is a plain name inside the part directory.
_ID = re.compile(r"[A-Za-z0-9_-]{1,200}")


def run_file_name(name: str) -> str:
    """A per-run file name drape answered with: `<id>.json` for a plain id, else refused (no
    path from a worker is ever joined to a local directory as given)."""
    if not (isinstance(name, str) and name.endswith(".json")
            and _ID.fullmatch(name[:-len(".json")])):
        raise DrapeError(f"drape task answered with a file name {name!r} that is not "
                         "`<task id>.json`")
    return name


def _die_with_parent() -> None:
    """In the drape child: SIGTERM when the worker process dies (Linux), so a killed worker
    leaves no orphan run behind; drape stops at its next step boundary."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _child_env() -> dict[str, str]:
    """The drape child's environment: the worker's, without the glibc malloc trim threshold
    that Dask's nanny sets for its Python workers (`distributed.nanny.pre-spawn-environ`,
    65536). With it drape's allocator hands memory back and faults it in again all the time:
    ~0.01 s more system time per run of the default survey, 10-20 % of the run's wall time."""
    env = dict(os.environ)
    try:
        import dask

        nanny = dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {}
    except ImportError:
        nanny = {}
    key = "MALLOC_TRIM_THRESHOLD_"
    if key in nanny and env.get(key) == str(nanny[key]):
        del env[key]
    return env
