"""The four SSP 1.0 connection transformations with real FMUs of every type:
tests/foreign/systems/transformations.ssd (two instances of the foreign Types FMU, src driving
dst: km -> m and a LinearTransformation on the Real, a Boolean, an Integer and an Enumeration
mapping) in drape and in a master written here with fmpy's FMU2Slave, compared column by
column: Real columns to 1e-12 of the column's scale (max |value|, at least 1), Integer,
Boolean and Enumeration columns exactly.

The master applies the transformations as SSP 1.0 §4.5.2 defines them, independently of
drape's code: a Real value goes from its FMU variable's unit to its connector's, from the start
connector's unit to the end connector's through SI (value_SI = factor*x + offset, units from
ssd:Units, else the FMU's UnitDefinitions), then through the LinearTransformation
(factor*x + offset, after the conversion, §4.5.2.1), then into the end variable's unit; the
mappings look the value up among their MapEntry elements and keep it unchanged when it has
none (§4.5.2.2-4), the enumeration mapping by item names through each FMU's enumeration type.
It steps as docs/orchestrator.md, "Time and stepping", says drape does: t_k the double nearest
the decimal k*h, fmi2DoStep(t_k, h); initialization one component at a time in stepping order,
its connected inputs from the components already initialized; Gauss-Seidel in stepping order,
each component's inputs from its sources' latest outputs; Jacobi with every input from the
outputs of the end of the previous step.

libcosim (libcosimpy 0.0.6, in a subprocess: tests/examples/libcosim_run.py) aborts on the
file's Enumeration connectors. Without the enumeration parts it runs, applies the linear
transformation, but neither converts the units nor applies the Boolean and Integer mappings:
a documented difference, asserted below.
"""
import pathlib
import subprocess
import sys
import xml.etree.ElementTree as ET
from decimal import Decimal

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "examples"))
sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
from common import FMU_DIR, DrapeCsv, drape_binary  # noqa: E402

FOREIGN = FMU_DIR / "foreign"
SSD = ROOT / "tests" / "foreign" / "systems" / "transformations.ssd"
SSP_SCHEMA = pathlib.Path(fmpy.__file__).parent / "ssp" / "schema" / \
    "SystemStructureDescription.xsd"  # SSP 1.0, as fmpy 0.3.32 ships it
TOL = 1e-12
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@pytest.fixture(scope="module")
def foreign():
    if not (FOREIGN / "Types.fmu").exists():
        pytest.fail(f"no Types.fmu in {FOREIGN}: run `cargo xtask fmus` first")
    return FOREIGN


def drape_run(target, out, *args):
    """`drape run target -o out -q --fmu-dir <foreign> args...`, which must succeed; its CSV."""
    cmd = [str(drape_binary()), "run", str(target), "-o", str(out), "-q",
           "--fmu-dir", str(FOREIGN), *map(str, args)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"{' '.join(cmd)} exited with {r.returncode}:\n{r.stderr}"
    return DrapeCsv(out)


# ---- the FMU and the file -------------------------------------------------------------------


def test_fmpy_validate_fmu_finds_no_problem_in_types(foreign):
    assert validate_fmu(str(foreign / "Types.fmu")) == []


def test_the_system_file_is_valid_ssp_1_0_without_drape_annotations():
    from lxml import etree
    schema = etree.XMLSchema(etree.parse(str(SSP_SCHEMA)))
    doc = etree.parse(str(SSD))
    assert schema.validate(doc), schema.error_log
    assert "com.drape" not in SSD.read_text()


# ---- a master over fmpy's FMU2Slave ------------------------------------------------------------


def units_of(elements):
    """{name: (base-unit exponents, factor, offset)} of ssc:Unit elements."""
    out = {}
    for u in elements:
        b = u.find("ssc:BaseUnit", NS)
        out[u.get("name")] = (tuple(int(b.get(k, "0")) for k in BASE),
                              float(b.get("factor", "1")), float(b.get("offset", "0")))
    return out


def fmu_units(md):
    return {u.name: (tuple(getattr(u.baseUnit, k) or 0 for k in BASE),
                     float(u.baseUnit.factor or 1.0), float(u.baseUnit.offset or 0.0))
            for u in md.unitDefinitions if u.baseUnit is not None}


def convert(x, a, b):
    """x in unit a (name, definition) into unit b, through SI; no unit or equal names: x."""
    if a is None or b is None or a[0] == b[0]:
        return x
    (ea, fa, oa), (eb, fb, ob) = a[1], b[1]
    assert ea == eb, f"{a[0]} and {b[0]} are different quantities"
    return (fa * x + oa - ob) / fb


def xs_boolean(text):
    return {"true": True, "1": True, "false": False, "0": False}[text.strip()]


class Component:
    def __init__(self, name, element, ssd_units, workdir):
        self.name = name
        path = FOREIGN / element.get("source")
        self.md = fmpy.read_model_description(str(path))
        unzip = fmpy.extract(str(path), unzipdir=str(workdir / name))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output"]
        self.values = {}
        self.initialized = False
        own = fmu_units(self.md)
        # a connector's unit is defined by the .ssd's Units, else the FMU's; a variable's by
        # the FMU's UnitDefinitions, else the .ssd's
        self.connector_unit, self.variable_unit = {}, {}
        for c in element.findall("ssd:Connectors/ssd:Connector", NS):
            real = c.find("ssc:Real", NS)
            if real is not None and real.get("unit"):
                u = real.get("unit")
                self.connector_unit[c.get("name")] = (u, ssd_units.get(u) or own[u])
        for v in self.md.modelVariables:
            if v.type == "Real" and v.unit:
                self.variable_unit[v.name] = (v.unit, own.get(v.unit) or ssd_units[v.unit])

    def items(self, var):
        """{item name: value} and {value: item name} of an Enumeration variable's type."""
        items = self.vars[var].declaredType.items
        return {i.name: int(i.value) for i in items}, {int(i.value): i.name for i in items}

    def set(self, pairs):
        by_type = {}
        for name, x in pairs:
            v = self.vars[name]
            by_type.setdefault(v.type, ([], []))
            by_type[v.type][0].append(v.valueReference)
            by_type[v.type][1].append(x)
        for ty, (vrs, xs) in by_type.items():
            if ty == "Real":
                self.fmu.setReal(vrs, [float(x) for x in xs])
            elif ty == "Boolean":
                self.fmu.setBoolean(vrs, [bool(x) for x in xs])
            else:  # Integer and Enumeration
                self.fmu.setInteger(vrs, [int(x) for x in xs])

    def read(self):
        for ty in ("Real", "Integer", "Enumeration", "Boolean"):
            vs = [v for v in self.outputs if v.type == ty]
            if not vs:
                continue
            vrs = [v.valueReference for v in vs]
            got = (self.fmu.getReal(vrs) if ty == "Real" else
                   self.fmu.getBoolean(vrs) if ty == "Boolean" else self.fmu.getInteger(vrs))
            self.values.update((v.name, x) for v, x in zip(vs, got))


class Connection:
    """One ssd:Connection with the function SSP 1.0 gives it from source value to input."""

    def __init__(self, element, comps):
        g = element.get
        self.src, self.out = comps[g("startElement")], g("startConnector")
        self.dst, self.inp = comps[g("endElement")], g("endConnector")
        self.suppress = g("suppressUnitConversion", "false") == "true"
        self.kind, self.map = None, {}
        transformations = [t for t in element if t.tag.endswith("Transformation")]
        assert len(transformations) <= 1
        for t in transformations:
            self.kind = t.tag.split("}")[1]
            entries = [(e.get("source"), e.get("target")) for e in t.findall("ssc:MapEntry", NS)]
            if self.kind == "LinearTransformation":
                self.linear = (float(t.get("factor", "1")), float(t.get("offset", "0")))
            elif self.kind == "BooleanMappingTransformation":
                self.map = {xs_boolean(s): xs_boolean(d) for s, d in entries}
            elif self.kind == "IntegerMappingTransformation":
                self.map = {int(s): int(d) for s, d in entries}
            elif self.kind == "EnumerationMappingTransformation":
                self.map = dict(entries)
            else:
                raise ValueError(self.kind)

    def value(self):
        """The source's latest output as the input receives it."""
        x = self.src.values[self.out]
        ty = self.src.vars[self.out].type
        if ty == "Real":
            s, d = self.src, self.dst
            x = convert(x, s.variable_unit.get(self.out), s.connector_unit.get(self.out))
            if not self.suppress:
                x = convert(x, s.connector_unit.get(self.out), d.connector_unit.get(self.inp))
            if self.kind == "LinearTransformation":
                factor, offset = self.linear
                x = factor * x + offset
            return convert(x, d.connector_unit.get(self.inp), d.variable_unit.get(self.inp))
        if self.kind == "EnumerationMappingTransformation":
            _, src_names = self.src.items(self.out)
            dst_values, _ = self.dst.items(self.inp)
            name = src_names[int(x)]
            return dst_values[self.map.get(name, name)]  # unmapped: the item keeps its name
        return self.map.get(x, x)  # Boolean and Integer maps; unmapped values are kept


def fmpy_run(ssd, jacobi, workdir):
    """(column names, rows), rows[k] = [t_k, every output of every component]."""
    root = ET.parse(ssd).getroot()
    system = root.find("ssd:System", NS)
    ssd_units = units_of(root.findall("ssd:Units/ssc:Unit", NS))
    elements = system.findall("ssd:Elements/ssd:Component", NS)
    comps = {e.get("name"): Component(e.get("name"), e, ssd_units, workdir) for e in elements}
    conns = [Connection(c, comps) for c in system.findall("ssd:Connections/ssd:Connection", NS)]
    experiment = root.find("ssd:DefaultExperiment", NS)
    start = Decimal(experiment.get("startTime"))
    stop = Decimal(experiment.get("stopTime"))
    h = Decimal(root.find(".//osp:FixedStepAlgorithm", NS).get("baseStepSize"))
    ticks = int((stop - start) / h)

    def time(k):
        return float(start + k * h)  # the double nearest the decimal

    # stepping order: topological, ties by declaration order
    declared = list(comps.values())
    order, done = [], set()
    while len(order) < len(declared):
        c = next(c for c in declared if c.name not in done and
                 all(k.src.name in done for k in conns if k.dst is c))
        order.append(c)
        done.add(c.name)

    def inputs(c, ready=lambda k: True):
        return [(k.inp, k.value()) for k in conns if k.dst is c and ready(k)]

    names = ["time"] + [f"{c.name}.{v.name}" for c in declared for v in c.outputs]

    def row(k):
        return [time(k)] + [float(c.values[v.name]) for c in declared for v in c.outputs]

    for c in declared:
        c.fmu.instantiate(visible=False, loggingOn=False)
    for c in declared:
        c.fmu.setupExperiment(startTime=time(0), stopTime=float(stop))
    for c in order:
        c.fmu.enterInitializationMode()
        c.set(inputs(c, lambda k: k.src.initialized))
        c.fmu.exitInitializationMode()
        c.read()
        c.initialized = True
    rows = [row(0)]
    for k in range(ticks):
        if jacobi:
            frozen = {c.name: inputs(c) for c in order}
            for c in order:
                c.set(frozen[c.name])
                c.fmu.doStep(currentCommunicationPoint=time(k), communicationStepSize=float(h))
            for c in order:
                c.read()
        else:
            for c in order:
                c.set(inputs(c))
                c.fmu.doStep(currentCommunicationPoint=time(k), communicationStepSize=float(h))
                c.read()
        rows.append(row(k + 1))
    for c in declared:
        c.fmu.terminate()
        c.fmu.freeInstance()
    types = {f"{c.name}.{v.name}": v.type for c in declared for v in c.outputs}
    return names, rows, types


def assert_columns_match(names, rows, types, got, what):
    ref = np.array(rows, dtype=float)
    val = np.array(got.rows, dtype=float)
    assert got.names == names, f"{what}: {got.names} != {names}"
    assert val.shape == ref.shape, f"{what}: {val.shape} != {ref.shape}; {got.status}"
    for j, name in enumerate(names):
        if j > 0 and types[name] != "Real":
            assert np.array_equal(val[:, j], ref[:, j]), (name, val[:, j], ref[:, j])
            continue
        scale = max(1.0, float(np.abs(ref[:, j]).max()))
        err = np.abs(val[:, j] - ref[:, j])
        k = int(err.argmax())
        assert err[k] <= TOL * scale, (f"{what}: {name} differs by {err[k]:.3g} at t = "
                                       f"{ref[k, 0]!r}: drape {val[k, j]!r}, fmpy {ref[k, j]!r}")


@pytest.mark.parametrize("jacobi", [False, True], ids=["gauss-seidel", "jacobi"])
def test_drape_equals_the_fmpy_master(foreign, tmp_path, jacobi):
    names, rows, types = fmpy_run(SSD, jacobi, tmp_path)
    assert len(rows) == 21 and rows[-1][0] == 2.0
    j = names.index
    # the master's own rows carry the transformations: at t_1 dst has received (Gauss-Seidel)
    # src's 0.1 km, true, 1, fast, or (Jacobi) its initial 0 km, false, 0, slow
    dst = [rows[1][j(n)] for n in ("dst.r_out", "dst.b_out", "dst.i_out", "dst.e_out")]
    assert dst == ([2.0 * (1000.0 * 0.1) + 0.5, 0, 11, 3] if not jacobi else [0.5, 1, 10, 2])
    args = ["--jacobi"] if jacobi else []
    got = drape_run(SSD, tmp_path / "drape.csv", *args)
    assert_columns_match(names, rows, types, got, f"transformations.ssd jacobi={jacobi}")
    assert got.status == "# status: completed (20 steps)"


# ---- libcosim -------------------------------------------------------------------------------

RUNNER = ROOT / "tests" / "examples" / "libcosim_run.py"


def without_enumerations(ssd, out):
    """The file without its Enumeration connectors, the connection between them and
    ssd:Enumerations (what libcosim 0.11 can load)."""
    for prefix, uri in NS.items():
        ET.register_namespace(prefix, uri)
    tree = ET.parse(ssd)
    root = tree.getroot()
    system = root.find("ssd:System", NS)
    for connectors in system.findall("ssd:Elements/ssd:Component/ssd:Connectors", NS):
        for c in connectors.findall("ssd:Connector", NS):
            if c.find("ssc:Enumeration", NS) is not None:
                connectors.remove(c)
    connections = system.find("ssd:Connections", NS)
    for c in connections.findall("ssd:Connection", NS):
        if c.find("ssc:EnumerationMappingTransformation", NS) is not None:
            connections.remove(c)
    root.remove(root.find("ssd:Enumerations", NS))
    tree.write(out, xml_declaration=True, encoding="UTF-8")
    return out


def libcosim(ssd, d, name):
    import make_ssp
    ssp = make_ssp.pack(ssd, d / f"{name}.ssp", [FOREIGN])
    return subprocess.run([sys.executable, str(RUNNER), str(ssp), str(d / f"{name}.csv"),
                           "--stop-time", "2", "--order", "src,dst"],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def libcosim_runs(foreign, tmp_path_factory):
    pytest.importorskip("libcosimpy", reason="libcosimpy (pinned in tests/requirements.txt) "
                        "is not installed")
    d = tmp_path_factory.mktemp("transformations_libcosim")
    variant = without_enumerations(SSD, d / "no_enumerations.ssd")
    return {"full": libcosim(SSD, d, "full"), "variant": libcosim(variant, d, "variant"),
            "variant_csv": d / "variant.csv", "variant_ssd": variant}


def test_libcosim_aborts_on_the_enumeration_connectors(libcosim_runs):
    r = libcosim_runs["full"]
    assert r.returncode != 0, r.stdout
    out = r.stdout + r.stderr
    assert "Don't know how to handle Enumeration type" in out, out[-3000:]


def test_libcosim_applies_the_linear_transformation_but_no_unit_conversion_nor_mapping(
        libcosim_runs, tmp_path):
    """The variant without enumerations: libcosim (Jacobi, rows from t_1, FMI Enumeration
    variables ignored with a warning) gives dst.r_out = 2 r_src + 0.5 of src's previous r_src
    (no km -> m), dst.b_out and dst.i_out = src's previous b_src and i_src unchanged (the
    mappings ignored); drape --jacobi applies all three. src's columns agree."""
    r = libcosim_runs["variant"]
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    assert "FMI 2.0 Enumeration variable type not supported, variable with name e_src" \
        in r.stdout + r.stderr
    lc = DrapeCsv(libcosim_runs["variant_csv"])
    dr = drape_run(libcosim_runs["variant_ssd"], tmp_path / "drape.csv", "--jacobi")
    enum = {"src.e_out", "src.e_src", "dst.e_out", "dst.e_src"}
    assert lc.names == [n for n in dr.names if n not in enum]
    assert len(lc.rows) == 20 and len(dr.rows) == 21

    def col(csv, name, skip=0):
        return np.array(csv.column(name))[skip:]

    for name in lc.names[1:]:
        if name.startswith("src.") or name.endswith("_src"):
            a, b = col(lc, name), col(dr, name, 1)
            assert np.abs(a - b).max() <= TOL * max(1.0, np.abs(b).max()), name
    # what reached dst during the step to t_k: src's outputs at t_{k-1} (t_0: 0, false, 0)
    prev = {v: np.concatenate([[0.0], col(lc, f"src.{v}")[:-1]])
            for v in ("r_src", "b_src", "i_src")}
    assert np.array_equal(col(lc, "dst.r_out"), 2.0 * prev["r_src"] + 0.5)
    assert np.array_equal(col(lc, "dst.b_out"), prev["b_src"])
    assert np.array_equal(col(lc, "dst.i_out"), prev["i_src"])
    # drape: km -> m, then 2 x + 0.5; true <-> false; 0, 1, 2 -> 10, 11, 12, 3 kept
    seen = {v: col(dr, f"src.{v}")[:-1] for v in ("r_src", "b_src", "i_src")}
    assert np.array_equal(col(dr, "dst.r_out", 1), 2.0 * (1000.0 * seen["r_src"]) + 0.5)
    assert np.array_equal(col(dr, "dst.b_out", 1), 1.0 - seen["b_src"])
    assert np.array_equal(col(dr, "dst.i_out", 1),
                          np.where(seen["i_src"] < 3, seen["i_src"] + 10, seen["i_src"]))
