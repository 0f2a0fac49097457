"""Shared by tests/test_interop_*.py and regenerate.py: where things are, how to run `drape`,
how to read its CSV, and the committed reference run.

The reference (REFERENCE_CSV) is `drape run` of the shipped system, Gauss-Seidel, for
REFERENCE_STOP seconds with REFERENCE_SET; regenerate it with

    .venv/bin/python tests/reference/interop/regenerate.py
"""
import csv
import os
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[3]
HERE = pathlib.Path(__file__).resolve().parent
SSD = ROOT / "systems" / "auv_survey.ssd"
FMU_DIR = pathlib.Path(os.environ.get("DRAPE_FMU_DIR", ROOT / "target" / "fmus"))

# The reference run: the paper's smoothed planner, so that every FMU (including the
# Planner's decisions every update_period) does something non-trivial; 60 s keeps the
# committed CSV small (601 rows, ~330 kB).
REFERENCE_CSV = HERE / "auv_survey_gs_60s.csv"
REFERENCE_STOP = 60
REFERENCE_SET = ("planner.mode=smoothed",)
REGENERATE = ".venv/bin/python tests/reference/interop/regenerate.py"


def drape_binary():
    """$DRAPE_BIN, else the newest of <target>/{release,debug}/drape (<target> is
    $CARGO_TARGET_DIR or ./target), else build it (debug)."""
    if os.environ.get("DRAPE_BIN"):
        return pathlib.Path(os.environ["DRAPE_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    found = [p for p in (target / "release" / "drape", target / "debug" / "drape") if p.exists()]
    if not found:
        subprocess.run(["cargo", "build", "-q", "-p", "drape"], cwd=ROOT, check=True)
        found = [target / "debug" / "drape"]
    return max(found, key=lambda p: p.stat().st_mtime)


def run_drape(system, out, stop_time, sets=(), jacobi=False, cwd=ROOT):
    """`drape run` with the FMUs of FMU_DIR; returns the CompletedProcess (checked)."""
    cmd = [str(drape_binary()), "run", str(system), "-o", str(out), "--stop-time", str(stop_time),
           "--fmu-dir", str(FMU_DIR), "-q"]
    for s in sets:
        cmd += ["--set", s]
    if jacobi:
        cmd.append("--jacobi")
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited with {r.returncode}:\n{r.stderr}")
    return r


class DrapeCsv:
    """A drape result CSV: `# key: value` header lines, column names, rows as text and floats."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        self.comments, self.text_rows = [], []
        with open(path, newline="") as f:
            lines = f.read().splitlines()
        body = []
        for line in lines:
            (self.comments if line.startswith("#") else body).append(line)
        rows = list(csv.reader(body))
        self.names = rows[0]
        self.text_rows = rows[1:]
        self.rows = [[float(x) for x in r] for r in self.text_rows]
        self.status = self.comments[-1] if self.comments else ""

    def column(self, name):
        j = self.names.index(name)
        return [r[j] for r in self.rows]

    def parameters(self, origin_not="[start value]"):
        """{component.variable: value text} of the parameter lines not set from start values."""
        out = {}
        for c in self.comments:
            if c.startswith("# parameter ") and not c.endswith(origin_not):
                name, rest = c[len("# parameter "):].split(": ", 1)
                out[name] = rest.split(" ")[0]
        return out


def ssp_archive(dest, ssd=SSD):
    """A system (default: the shipped one) packed as an .ssp with the FMUs of FMU_DIR
    (tests/examples/make_ssp.py: only the `source` paths change)."""
    import sys
    sys.path.insert(0, str(ROOT / "tests" / "examples"))
    import make_ssp
    return make_ssp.pack(ssd, dest, [FMU_DIR])
