"""An SSP 1.0 linear transformation and a unit conversion, run by libcosim (libcosimpy from
PyPI, in a subprocess: tests/examples/libcosim_run.py) and by drape (`drape run --jacobi`:
libcosim's fixed-step algorithm is a Jacobi master).

The system: the Vehicle FMU (tau = 0.01 bound by an inline parameter set, so that z moves)
feeding two PassThrough FMUs (y = u):

* vehicle.z -> p.u through `<ssc:LinearTransformation factor="1.3" offset="50"/>`:
  libcosim 0.11 applies it as `offset + factor * x` (its linear_transformation function),
  drape as `factor * x + offset`: the same double; compared to 1e-12 of the column's scale
  (the only difference between the two masters is libcosim's step-size rounding, see
  tests/test_interop_libcosim.py).
* vehicle.z [m] -> q.u, whose connector declares the unit km (`ssd:Units`): drape converts
  (q.y = z / 1000); libcosim 0.11 reads no unit at all (its SSP parser reads neither
  `unit`, `ssd:Units` nor `suppressUnitConversion`), so it passes z unconverted: q.y = z.
  With `suppressUnitConversion="true"` on that connection drape agrees with libcosim.

libcosim also ignores the mapping transformations (Boolean/Integer/Enumeration: its parser
reads only `ssc:LinearTransformation`) and aborts on Enumeration connectors, so those are
tested in drape only (orchestrator/tests/ssp_features.rs).
"""
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from conftest import ROOT

pytest.importorskip("libcosimpy", reason="libcosimpy is not installed: PyPI has wheels only "
                    "for CPython 3.x manylinux_2_28 x86_64 / win_amd64 (libcosimpy==0.0.6)")

sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
from common import FMU_DIR, DrapeCsv, run_drape  # noqa: E402

STOP = 20
TOL = 1e-12
RUNNER = ROOT / "tests" / "examples" / "libcosim_run.py"

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="transformations"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="transformations">
    <ssd:Elements>
      <ssd:Component name="vehicle" source="resources/Vehicle.fmu">
        <ssd:Connectors>
          <ssd:Connector name="tau" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="z" kind="output"><ssc:Real unit="m"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="thrust"><ssv:Parameters>
            <ssv:Parameter name="tau"><ssv:Real value="0.01"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="p" source="resources/PassThrough.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="q" source="resources/PassThrough.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="km"/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="vehicle" startConnector="z" endElement="p" endConnector="u">
        <ssc:LinearTransformation factor="1.3" offset="50"/>
      </ssd:Connection>
      <ssd:Connection startElement="vehicle" startConnector="z" endElement="q" endConnector="u"SUPPRESS/>
    </ssd:Connections>
  </ssd:System>
  <ssd:Units>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
    <ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit>
  </ssd:Units>
  <ssd:DefaultExperiment startTime="0">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.1"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def archive(path, suppress):
    text = SSD.replace("SUPPRESS", ' suppressUnitConversion="true"' if suppress else "")
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", text)
        z.write(FMU_DIR / "Vehicle.fmu", "resources/Vehicle.fmu")
        z.write(FMU_DIR / "PassThrough.fmu", "resources/PassThrough.fmu")
    return path


def libcosim(system, out):
    r = subprocess.run([sys.executable, str(RUNNER), str(system), str(out),
                        "--stop-time", str(STOP), "--order", "vehicle,p,q"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    return DrapeCsv(out)


@pytest.fixture(scope="module")
def runs(fmu_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("ssp_transformations")
    out = {}
    for suppress in (False, True):
        ssp = archive(d / f"t{int(suppress)}.ssp", suppress)
        out[suppress] = {
            "libcosim": libcosim(ssp, d / f"libcosim{int(suppress)}.csv"),
            "drape": (run_drape(ssp, d / f"drape{int(suppress)}.csv", STOP, jacobi=True),
                      DrapeCsv(d / f"drape{int(suppress)}.csv"))[1],
        }
    return out


def columns(csv, *names):
    return np.array([csv.column(n) for n in names])


def test_linear_transformation_agrees_with_libcosim(runs):
    lc, dr = runs[False]["libcosim"], runs[False]["drape"]
    assert lc.names == dr.names
    assert len(lc.rows) == STOP * 10 and len(dr.rows) == STOP * 10 + 1
    z_lc, p_lc = columns(lc, "vehicle.z", "p.y")
    z_dr, p_dr = columns(dr, "vehicle.z", "p.y")
    z_dr, p_dr = z_dr[1:], p_dr[1:]  # libcosimpy samples from t_1
    assert np.ptp(z_dr) > 0.5  # z moves (0.65 m in 20 s): the values are not all one
    scale = np.abs(p_dr).max()
    assert np.abs(p_lc - p_dr).max() <= TOL * scale
    assert np.abs(z_lc - z_dr).max() <= TOL * np.abs(z_dr).max()
    # both are factor * z + offset of the z that reached p (one step earlier, Jacobi)
    z_seen = np.array(dr.column("vehicle.z"))[:-1]
    assert np.array_equal(p_dr, 1.3 * z_seen + 50.0)


def test_unit_conversion_is_drape_s_libcosim_ignores_units(runs):
    lc, dr = runs[False]["libcosim"], runs[False]["drape"]
    q_lc = np.array(lc.column("q.y"))
    q_dr = np.array(dr.column("q.y"))[1:]
    z_seen = np.array(dr.column("vehicle.z"))[:-1]
    # m -> km through SI: (1 / 1000) * z, the factor m's 1 over km's 1000
    assert np.array_equal(q_dr, (1.0 / 1000.0) * z_seen)
    assert np.abs(q_lc - 1000.0 * q_dr).max() <= TOL * np.abs(q_lc).max()  # libcosim: no conversion
    # every other column agrees
    for name in lc.names[1:]:
        if name == "q.y":
            continue
        a, b = np.array(lc.column(name)), np.array(dr.column(name))[1:]
        s = np.abs(b).max()
        assert np.abs(a - b).max() <= TOL * (s if s > 0 else 1.0), name


def test_with_suppress_unit_conversion_drape_and_libcosim_agree_everywhere(runs):
    lc, dr = runs[True]["libcosim"], runs[True]["drape"]
    assert lc.names == dr.names
    for name in lc.names[1:]:
        a, b = np.array(lc.column(name)), np.array(dr.column(name))[1:]
        s = np.abs(b).max()
        assert np.abs(a - b).max() <= TOL * (s if s > 0 else 1.0), name
    assert runs[True]["libcosim"].column("q.y") == runs[False]["libcosim"].column("q.y")
