#!/usr/bin/env python3
"""Reference data for drape's zero-phase Butterworth (orchestrator/survey/src/reduce/butter.rs).

Writes, for each case below, tests/reference/butter_<name>.csv with the SOS
coefficients of scipy.signal.butter(5, fc, fs=fs, output='sos') in '#' header
lines and two columns: the input signal x and scipy.signal.sosfiltfilt(sos, x)
(default odd padding, padlen = 3 * ntaps).

Run with the pinned interpreter:  /work/main/.venv/bin/python tests/reference/make_filter_reference.py
(scipy version pinned in tests/requirements.txt; the version used is recorded in each file).
The inputs are deterministic (closed-form plus a seeded numpy PCG64 stream), so rerunning
reproduces the files bit for bit with the same scipy/numpy.
"""
from pathlib import Path

import numpy as np
import scipy
import scipy.signal

HERE = Path(__file__).resolve().parent
ORDER = 5

# name, fs (Hz), fc (Hz), n samples
CASES = [
    ("fs10_fc0.1", 10.0, 0.1, 1200),   # the survey default: 10 Hz sensors, 10 m at 1 m/s
    ("fs10_fc0.5", 10.0, 0.5, 400),    # a faster cutoff (e.g. 2 m resolution or 5 m/s)
    ("fs10_fc0.1_short", 10.0, 0.1, 19),  # the shortest signal sosfiltfilt accepts (len > padlen = 18)
]


def signal(n: int, fs: float, seed: int) -> np.ndarray:
    t = np.arange(n) / fs
    rng = np.random.Generator(np.random.PCG64(seed))
    return (
        1.5
        + 0.3 * t / max(t[-1], 1.0)
        + np.sin(2 * np.pi * 0.03 * t)
        + 0.5 * np.sin(2 * np.pi * 0.4 * t + 0.7)
        + 0.2 * rng.standard_normal(n)
    )


def main() -> None:
    for i, (name, fs, fc, n) in enumerate(CASES):
        sos = scipy.signal.butter(ORDER, fc, fs=fs, output="sos")
        x = signal(n, fs, seed=1000 + i)
        y = scipy.signal.sosfiltfilt(sos, x)
        path = HERE / f"butter_{name}.csv"
        with path.open("w", newline="\n") as f:
            f.write(f"# scipy {scipy.__version__}, numpy {np.__version__}\n")
            f.write(f"# butter(order={ORDER}, fc={fc!r}, fs={fs!r}, output='sos') + sosfiltfilt (odd padding)\n")
            f.write(f"# order={ORDER}\n# fs={fs!r}\n# fc={fc!r}\n")
            for row in sos:
                f.write("# sos=" + ",".join(repr(float(v)) for v in row) + "\n")
            f.write("x,y\n")
            for xi, yi in zip(x, y):
                f.write(f"{float(xi)!r},{float(yi)!r}\n")
        print(f"wrote {path.relative_to(HERE.parent.parent)} ({n} samples)")


if __name__ == "__main__":
    main()
