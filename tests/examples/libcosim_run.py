"""Copy me: run an SSP system (.ssp archive, or a directory/.ssd file) in libcosim through
libcosimpy (PyPI) and write every output of every component after each step to a CSV.

    .venv/bin/python tests/examples/libcosim_run.py system.ssp out.csv --stop-time 300

libcosim reads the step from the SSD's <osp:FixedStepAlgorithm baseStepSize="0.1"/>. Its
fixed-step algorithm is a Jacobi master: all components step in parallel on the inputs
transferred at the end of the previous step (drape: `drape run --jacobi`). It ignores the
`com.drape.delay` annotation (every connection is one step late anyway).

libcosimpy only samples after a step, so the CSV starts at t_1 = h, not at t_0. Column names
are `<component>.<variable>`, components in the SSD's declaration order (pass --order to
choose), variables in model order. libcosim aborts the process on some unsupported SSP
content, so callers that must survive it run this script in a subprocess.
"""
import argparse
import csv
import sys

from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

NS_PER_S = 1_000_000_000


def run(path, stop_time, step=0.1, order=None):
    ex = CosimExecution.from_ssp_file(path)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    slaves = {s.name.decode(): s.index for s in ex.slave_infos()}
    names = order or list(slaves)
    cols = []  # (column name, slave index, type, value reference)
    for name in names:
        idx = slaves[name]
        for v in ex.slave_variables(idx):
            if v.causality == CosimVariableCausality.OUTPUT.value:
                cols.append((f"{name}.{v.name.decode()}", idx, v.type, v.reference))
    steps = round(stop_time / step)
    rows = []
    for k in range(1, steps + 1):
        if not ex.step():
            raise RuntimeError(f"libcosim step {k} failed: {ex.status()}")
        row = [k * round(step * NS_PER_S) / NS_PER_S]
        for _, idx, ty, vr in cols:
            if ty == CosimVariableType.REAL.value:
                row.append(obs.last_real_values(idx, [vr])[0])
            elif ty == CosimVariableType.INTEGER.value:
                row.append(obs.last_integer_values(idx, [vr])[0])
            elif ty == CosimVariableType.BOOLEAN.value:
                row.append(int(obs.last_boolean_values(idx, [vr])[0]))
            else:
                row.append(float("nan"))
        rows.append(row)
    return ["time"] + [c[0] for c in cols], rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("system")
    ap.add_argument("out")
    ap.add_argument("--stop-time", type=float, required=True)
    ap.add_argument("--step", type=float, default=0.1, help="the SSD's base step (for time)")
    ap.add_argument("--order", help="comma-separated component names")
    ap.add_argument("--log-level", default="WARNING", choices=[x.name for x in CosimLogLevel])
    a = ap.parse_args(argv)
    log_output_level(CosimLogLevel[a.log_level])
    names, rows = run(a.system, a.stop_time, a.step, a.order.split(",") if a.order else None)
    with open(a.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for r in rows:
            w.writerow([repr(float(x)) for x in r])
    print(f"wrote {a.out}: {len(rows)} rows, {len(names) - 1} outputs")


if __name__ == "__main__":
    sys.exit(main())
