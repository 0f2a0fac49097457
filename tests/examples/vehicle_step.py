"""Copy me: load Vehicle.fmu in fmpy, apply a step in the commanded acceleration tau,
and plot depth and pitch.

    .venv/bin/python tests/examples/vehicle_step.py [path/to/Vehicle.fmu] [out.png]
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import fmpy  # noqa: E402


def simulate_step(fmu, tau_step=0.02, t_step=10.0, stop=120.0):
    # tau is an input: give it as a signal table (time, tau), held between samples
    inputs = np.array([(0.0, 0.0), (t_step, 0.0), (t_step, tau_step), (stop, tau_step)],
                      dtype=[("time", np.float64), ("tau", np.float64)])
    return fmpy.simulate_fmu(fmu, stop_time=stop, output_interval=0.1, input=inputs,
                             output=["z", "z_dot", "theta"])


def main():
    fmu = sys.argv[1] if len(sys.argv) > 1 else "target/fmus/Vehicle.fmu"
    out = sys.argv[2] if len(sys.argv) > 2 else "vehicle_step.png"
    r = simulate_step(fmu)
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    a.plot(r["time"], r["z"])
    a.invert_yaxis()  # depth is positive down
    a.set_ylabel("depth z [m]")
    b.plot(r["time"], np.degrees(r["theta"]))
    b.set_ylabel("pitch [deg]")
    b.set_xlabel("time [s]")
    fig.suptitle("Vehicle.fmu: step in tau at t = 10 s")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
