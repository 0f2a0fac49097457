"""Time libcosim (libcosimpy) stepping a system, for `cargo xtask bench` (benches/report/libcosim.rs).

    .venv/bin/python orchestrator/benches/libcosim_steps.py system.ssp STEPS

Loads the archive, takes one step (libcosim initializes the FMUs on the first step), then
times `simulate_until` over STEPS further steps of the SSD's base step, no observer: the
master and its FMI calls alone, start-up excluded. Prints one JSON line (the last; libcosim
logs its warnings to stdout):
{"seconds": ..., "steps": ...}.
"""
import json
import sys
import time

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

NS_PER_S = 1_000_000_000


def main(argv):
    path, steps = argv[1], int(argv[2])
    step_ns = round(float(argv[3]) * NS_PER_S) if len(argv) > 3 else NS_PER_S // 10
    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_ssp_file(path)
    if not ex.step():
        raise RuntimeError(f"libcosim first step failed: {ex.status()}")
    t = time.perf_counter()
    ok = ex.simulate_until((steps + 1) * step_ns)
    seconds = time.perf_counter() - t
    if not ok:
        raise RuntimeError(f"libcosim simulate_until failed: {ex.status()}")
    print(json.dumps({"seconds": seconds, "steps": steps}), flush=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
