"""`drape compare --tube` against an independent numpy version of the Modelica Association
csv-compare tube (docs/regression.md): both must give the same verdict, the same number of
failing points and the same first failing time on crafted cases (shifted event, spike, drift,
different time grids, a plain fmpy-style CSV).

The numpy version evaluates the band at each sample time t directly: the reference at the
window ends t ± dx (np.interp) and every reference vertex inside the window, min/max ∓ dy,
with csv-compare's sizing dx = tol·(time span), dy = tol·(value range).
"""
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
from common import drape_binary  # noqa: E402

TOL = 0.01


def numpy_tube(rt, ry, nt, ny, tol):
    dx = tol * (rt[-1] - rt[0])
    dy = tol * (ry.max() - ry.min())
    bad = []
    for t, v in zip(nt, ny):
        a, b = max(t - dx, rt[0]), min(t + dx, rt[-1])
        if a > b:
            continue
        inside = ry[(rt > a) & (rt < b)]
        vals = np.concatenate([np.interp([a, b], rt, ry), inside])
        if v > vals.max() + dy or v < vals.min() - dy:
            bad.append(t)
    return bad


def write_csv(path, t, y, plain=False):
    with open(path, "w") as f:
        if plain:
            f.write('"time","y"\n')
        else:
            f.write("# drape_version: test\ntime,y\n")
        for a, b in zip(t, y):
            f.write(f"{float(a)!r},{float(b)!r}\n")
        if not plain:
            f.write("# status: completed\n")


def drape_tube(ref, new, tol):
    r = subprocess.run([str(drape_binary()), "compare", str(ref), str(new), "--tube", str(tol),
                        "--atol", "0"], capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stdout + r.stderr
    m = re.search(r"FAIL y: (\d+) of (\d+) points out of tolerance, first at t = (\S+) s", r.stdout)
    failed, first = (int(m.group(1)), float(m.group(3))) if m else (0, None)
    return r.returncode == 0, failed, first, r.stdout


def smooth_step(t, t0):
    return 5.0 * (1.0 + np.tanh((t - t0) / 0.3))


T = np.arange(1001) * 0.1
T_OTHER = np.arange(1430) * 0.07  # 0 .. 100.03 s: another grid, interpolation needed
SIN = np.sin(T / 10.0)


def spiked():
    y = SIN.copy()
    y[700] += 0.5
    return y


CASES = {
    "event_shifted_inside": (T, smooth_step(T, 50.0), T, smooth_step(T, 50.6), True),
    "event_shifted_outside": (T, smooth_step(T, 50.0), T, smooth_step(T, 51.5), False),
    "event_shifted_other_grid": (T, smooth_step(T, 50.0), T_OTHER, smooth_step(T_OTHER, 50.4), True),
    "spike": (T, SIN, T, spiked(), False),
    "slow_drift": (T, SIN, T, SIN + 0.0006 * T, False),
    "drift_other_grid": (T, SIN, T_OTHER, np.sin(T_OTHER / 10.0) + 0.0006 * T_OTHER, False),
    "small_noise": (T, SIN, T, SIN + 0.004 * np.sin(37.0 * T), True),
}


@pytest.mark.parametrize("plain", [False, True], ids=["drape_csv", "plain_csv"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_drape_and_numpy_agree_on_the_tube(name, plain, tmp_path):
    rt, ry, nt, ny = CASES[name][:4]
    expect_pass = CASES[name][4]
    write_csv(tmp_path / "ref.csv", rt, ry)
    write_csv(tmp_path / "new.csv", nt, ny, plain=plain)
    bad = numpy_tube(rt, ry, nt, ny, TOL)
    passed, failed, first, out = drape_tube(tmp_path / "ref.csv", tmp_path / "new.csv", TOL)
    assert (len(bad) == 0) == expect_pass, f"numpy: {len(bad)} failing points"
    assert passed == expect_pass, out
    assert failed == len(bad), out
    if bad:
        assert first == pytest.approx(bad[0], abs=1e-12), out


def test_the_spike_and_the_drift_fail_where_expected():
    bad = numpy_tube(T, SIN, T, spiked(), TOL)
    assert bad == [pytest.approx(70.0)]
    # The drift leaves the band after it exceeds dy (0.02) plus the band's widening by dx.
    first = numpy_tube(T, SIN, T, SIN + 0.0006 * T, TOL)[0]
    assert 0.02 / 0.0006 < first < 100.0


def test_nan_and_huge_reference_values_never_widen_the_tube(tmp_path):
    """A NaN in the reference used to drop those points from the tube (NEW = 1e6 passed
    there), and ±1e308 made the tube infinitely high (anything passed)."""
    y = SIN.copy()
    y[400:410] = np.nan
    write_csv(tmp_path / "ref.csv", T, y)
    z = SIN.copy()
    z[400:410] = 1e6
    write_csv(tmp_path / "new.csv", T, z, plain=True)
    passed, _, _, out = drape_tube(tmp_path / "ref.csv", tmp_path / "new.csv", TOL)
    assert not passed and "reference NaN, NEW 1000000" in out, out
    # NaN where the reference is NaN passes.
    write_csv(tmp_path / "same.csv", T, y, plain=True)
    assert drape_tube(tmp_path / "ref.csv", tmp_path / "same.csv", TOL)[0]
    huge = SIN.copy()
    huge[300], huge[600] = 1e308, -1e308
    write_csv(tmp_path / "huge.csv", T, huge)
    write_csv(tmp_path / "flat.csv", T, np.full_like(T, 1e6), plain=True)
    passed, _, _, out = drape_tube(tmp_path / "huge.csv", tmp_path / "flat.csv", TOL)
    assert not passed and "no finite tube" in out, out
