"""fmpy's SSP support (fmpy.ssp, fmpy 0.3.32) on the shipped system: what works, and each gap
listed in the README ("fmpy's SSP support: gaps"), each asserted here so the list stays true.

Works: read_ssd validates systems/auv_survey.ssd (packed as an .ssp with the FMUs) against
the SSP 1.0 schema and reads its components, sources, connectors, 13 connections and units,
and, in a variant of the file with a planner binding (fixture `bound`: mode = smoothed as an
ssv:Enumeration and altitude_target = 30 as an ssv:Real, with an ssd:Enumerations block), the
binding's names, types and values; simulate_ssp runs the four FMUs in closed loop (a Jacobi
master: all components step, then all connections are transferred). The shipped file binds no
parameter (the default survey is the Planner's start value mode = constant_depth), so
simulate_ssp runs the default survey with no parameter_set and converges to drape --jacobi:
the first steps differ (see below) and from t = 200 s on every shared column agrees to 1e-8
of its scale (measured worst: 8.5e-11 of scale on vehicle.z_dot; 4.2e-10 m on depth).

Gaps:
* only .ssp archives: a bare .ssd raises BadZipFile;
* DefaultExperiment and the OSP step are not read (ssd.defaultExperiment is None):
  simulate_ssp defaults to stop_time = 1 s and step_size = stop_time / 100;
* the SSD's parameter bindings are read but not applied (`bound` runs the start values,
  constant_depth at 1950 - 20 = 1930 m, where drape applies the binding); parameters only via
  parameter_set, and an Enumeration value must be a number ('smoothed' raises ValueError in
  int(); '3' works);
* ssd:Enumerations is not read; connection annotations (com.drape.delay) are dropped;
* no initialization propagation: every connector starts at 0.0 and the first step sees 0 on
  every input (the SensorSuite gets z = 0: its first depth is ~0 m instead of 1900 m, and
  the controller saturates);
* no t_0 row: row k is labelled t_k but holds the outputs after the step t_k -> t_k+1;
* time is accumulated (t += h): 29.900000000000155 after 299 steps, and a run to 300 s
  does 3001 steps (the sum stays below 300);
* only connectors declared in the SSD are recorded (sensors.gravimeter,
  controller.z_est, ... are not).
"""
import sys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "examples"))
sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
import fmpy_master  # noqa: E402
from common import FMU_DIR, SSD, DrapeCsv, run_drape, ssp_archive  # noqa: E402

NS = fmpy_master.NS
# A variant of the shipped file with what it no longer contains: a planner binding (an
# Enumeration and a Real, both different from the start values), the mode connector and the
# PlannerMode enumeration (the example in the file's own comment).
BINDING = """
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="planner"><ssv:Parameters>
            <ssv:Parameter name="mode"><ssv:Enumeration value="smoothed"/></ssv:Parameter>
            <ssv:Parameter name="altitude_target"><ssv:Real value="30"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"""
MODE_CONNECTOR = """
          <ssd:Connector name="mode" kind="parameter"><ssc:Enumeration name="PlannerMode"/></ssd:Connector>"""
ENUMERATIONS = """<ssd:Enumerations>
    <ssc:Enumeration name="PlannerMode">
      <ssc:Item name="constant_depth" value="1"/>
      <ssc:Item name="constant_altitude" value="2"/>
      <ssc:Item name="smoothed" value="3"/>
    </ssc:Enumeration>
  </ssd:Enumerations>
  """


def bound_ssd_text():
    text = SSD.read_text()
    planner = text.index('<ssd:Component name="planner"')
    end = text.index("</ssd:Connectors>", planner)
    text = text[:end] + "  " + MODE_CONNECTOR.strip() + "\n        " + text[end:]
    end = text.index("</ssd:Connectors>", planner) + len("</ssd:Connectors>")
    text = text[:end] + BINDING + text[end:]
    units = text.index("<ssd:Units>")
    return text[:units] + ENUMERATIONS + text[units:]


@pytest.fixture(scope="module")
def ssp(fmu_dir, tmp_path_factory):
    return str(ssp_archive(tmp_path_factory.mktemp("ssp") / "auv_survey.ssp"))


@pytest.fixture(scope="module")
def bound(fmu_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("bound")
    (d / "auv_survey_bound.ssd").write_text(bound_ssd_text())
    return d / "auv_survey_bound.ssd", str(ssp_archive(d / "bound.ssp", d / "auv_survey_bound.ssd"))


def mode_parameter(value):
    ps = ParameterSet(name="planner_mode")
    p = Parameter(name="planner.mode")
    p.type, p.value = "Integer", value
    ps.parameters.append(p)
    return ps


def test_read_ssd_needs_an_ssp_archive():
    with pytest.raises(zipfile.BadZipFile):
        read_ssd(str(SSD))


def test_read_ssd_validates_and_reads_the_structure(ssp):
    ssd = read_ssd(ssp, validate=True)  # SSP 1.0 XSD
    root = ET.parse(SSD).getroot()
    comps = root.findall("ssd:System/ssd:Elements/ssd:Component", NS)
    assert [(c.name, c.source) for c in ssd.system.elements] == [
        (c.get("name"), c.get("source").replace("../target/fmus/", "resources/")) for c in comps]
    for mine, xml in zip(ssd.system.elements, comps):
        assert [(k.name, k.kind) for k in mine.connectors] == [
            (k.get("name"), k.get("kind")) for k in xml.findall("ssd:Connectors/ssd:Connector", NS)]
    system = fmpy_master.SystemFile(SSD, [FMU_DIR])
    assert [(c.startElement, c.startConnector, c.endElement, c.endConnector)
            for c in ssd.system.connections] == [c[:4] for c in system.connections]
    assert [u.name for u in ssd.units] == ["m", "m/s", "m/s2", "rad", "rad/s", "rad/s2"]
    assert all(e.parameterBindings == [] for e in ssd.system.elements)  # the file binds none
    # gaps: not read
    assert ssd.defaultExperiment is None
    assert not hasattr(ssd.system.connections[-1], "annotations")  # the delay is dropped


def test_read_ssd_reads_a_binding_but_not_the_enumerations(bound):
    ssd = read_ssd(bound[1], validate=True)
    planner = ssd.system.elements[3]
    assert planner.connectors[-1].name == "mode"
    (binding,) = planner.parameterBindings
    assert [(p.name, p.type, p.value) for p in binding.parameterValues[0].parameters] == [
        ("mode", "Enumeration", "smoothed"), ("altitude_target", "Real", "30")]
    assert "<ssd:Enumerations>" in bound[0].read_text() and ssd.enumerations == []  # gap


def test_simulate_ssp_defaults_ignore_the_ssd(ssp):
    r = simulate_ssp(ssp)  # DefaultExperiment says 0..1000 s at 0.1 s
    assert len(r) == 100 and r["time"][1] == 0.01


def test_simulate_ssp_gaps(ssp):
    r = simulate_ssp(ssp, stop_time=30.0, step_size=0.1)
    assert len(r) == 300 and r["time"][0] == 0.0  # no t_0 row; row 0 holds t_1's outputs
    assert r["time"][-1] != 29.9 and abs(r["time"][-1] - 29.9) < 1e-12  # accumulated
    # first step on zero inputs
    assert abs(r["vehicle.z"][0] - 1900.0) < 0.01 and abs(r["sensors.depth"][0]) < 1e-3
    assert r["controller.tau"][0] == -0.25  # saturated (tau_max)
    assert "sensors.gravimeter" not in r.dtype.names and "controller.z_est" not in r.dtype.names


def test_simulate_ssp_ignores_the_ssds_bindings(bound, tmp_path):
    ssd, archive = bound
    r = simulate_ssp(archive, stop_time=30.0, step_size=0.1)
    # start values (constant_depth, altitude_target 20: 1950 - 20 m), not the bound
    # smoothed / altitude_target = 30
    assert np.all(r["planner.z_goal"][1:] == 1930.0)
    # drape applies the same binding: the goal moves (smoothed)
    run_drape(ssd, tmp_path / "bound.csv", 30)
    ref = DrapeCsv(tmp_path / "bound.csv")
    assert ref.parameters()["planner.mode"] == "3" and ref.parameters()["planner.altitude_target"] == "30"
    assert np.ptp(ref.column("planner.z_goal")[1:]) > 1.0


def test_simulate_ssp_parameter_set_needs_numbers_for_enumerations(ssp):
    with pytest.raises(ValueError, match="smoothed"):
        simulate_ssp(ssp, stop_time=0.2, step_size=0.1, parameter_set=mode_parameter("smoothed"))
    r = simulate_ssp(ssp, stop_time=30.0, step_size=0.1, parameter_set=mode_parameter("3"))
    assert np.ptp(r["planner.z_goal"][1:]) > 1.0  # smoothed: the goal moves


def test_simulate_ssp_converges_to_drape_jacobi(ssp, tmp_path):
    stop = 300
    r = simulate_ssp(ssp, stop_time=float(stop), step_size=0.1)  # the file's defaults
    assert len(r) == stop * 10 + 1  # one step too many (time accumulated below 300)
    assert np.all(r["planner.z_goal"][1:] == 1930.0)  # constant_depth, the start value
    run_drape(SSD, tmp_path / "jacobi.csv", stop, jacobi=True)
    ref = DrapeCsv(tmp_path / "jacobi.csv")
    a = np.array(ref.rows[1:])  # drape's row k+1 = fmpy.ssp's row k
    shared = [n for n in ref.names[1:] if n in r.dtype.names]
    assert len(shared) == 13  # the connected outputs, z_ddot_start included
    late = r["time"][: stop * 10] >= 200.0
    worst = {}
    for n in shared:
        exp = a[:, ref.names.index(n)]
        got = r[n][: stop * 10]
        worst[n] = np.abs(got - exp)[late].max() / np.abs(exp).max()
    assert max(worst.values()) <= 1e-8, worst
    # and the start is really different (zero inputs in the first step)
    j = ref.names.index("sensors.depth")
    assert abs(r["sensors.depth"][0] - a[0, j]) > 1000.0
    print("worst scaled difference for t >= 200 s:", max(worst.items(), key=lambda kv: kv[1]))
