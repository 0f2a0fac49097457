"""drape's modelDescription reader (crate drape-fmi2, dumped by `drape inspect --json`) against
fmpy 0.3.32's `read_model_description`, attribute by attribute.

Sources: every FMU of `cargo xtask fmus`, a PythonFMU FMU built here, and hand-made model
descriptions (tests/fixtures/model_descriptions) with many type definitions, display units
with offsets, enumerations and inherited attributes, also with the TypeDefinitions reordered
and packed as a .fmu. Where fmpy does not read an attribute (reinit, a variable's
relativeQuantity, canHandleMultipleSetPerTimeInstant) it is compared with the XML as lxml
(fmpy's parser) reads it. "Effective" attributes (declared type applied) are compared with
fmpy's variable attribute, else its declaredType's, which is how fmpy's own validation
resolves units.
"""
import json
import math
import pathlib
import subprocess
import sys
import zipfile

import pytest
from fmpy.model_description import read_model_description
from lxml import etree

from conftest import EXPECTED_FMUS, FMU_DIR, ROOT

sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
from common import drape_binary  # noqa: E402

FIXTURES = ROOT / "tests" / "fixtures" / "model_descriptions"

GAIN = '''
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real, Boolean, String


class Gain(Fmi2Slave):
    """y = k*u"""

    author = "drape tests"
    description = "Foreign test FMU exported by PythonFMU"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 2.0
        self.u = 0.0
        self.y = 0.0
        self.n = 3
        self.flag = True
        self.label = "x"
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output, initial=Fmi2Initial.exact))
        self.register_variable(Integer("n", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Boolean("flag", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(String("label", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        self.y = self.k * self.u
        return True
'''


def drape_read(path):
    r = subprocess.run([str(drape_binary()), "inspect", "--json", str(path)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def num(x):
    """fmpy keeps numbers as text; drape writes JSON numbers, and INF/-INF/NaN as text."""
    return None if x is None else float(x)


def same_num(a, b):
    a, b = num(a), num(b)
    if a is None or b is None:
        return a is b
    return (math.isnan(a) and math.isnan(b)) or a == b


def xml_bool(text):
    return None if text is None else text in {"true", "1"}


def xml_root(path):
    if str(path).endswith(".xml"):
        return etree.parse(str(path)).getroot()
    with zipfile.ZipFile(path) as z:
        return etree.fromstring(z.read("modelDescription.xml"))


def type_elements(path):
    td = xml_root(path).find("TypeDefinitions")
    return [] if td is None else [t for t in td if t.tag == "SimpleType"]


def variable_elements(path):
    """The type element (<Real>, ...) and the <ScalarVariable> of every variable, via lxml."""
    root = xml_root(path)
    out = []
    for sv in root.find("ModelVariables"):
        if sv.tag != "ScalarVariable":
            continue
        ty = next(c for c in sv if c.tag in {"Real", "Integer", "Boolean", "String", "Enumeration"})
        out.append((sv, ty))
    return out


def compare(path, ours=None):
    """Every difference between drape's and fmpy's reading of `path` (empty: identical)."""
    ours = ours or drape_read(path)
    md = ours["modelDescription"]
    ref = read_model_description(str(path), validate=True)
    diffs = []

    def check(where, a, b, numeric=False):
        if not (same_num(a, b) if numeric else a == b):
            diffs.append(f"{where}: drape {a!r} != fmpy {b!r}")

    for a in ["fmiVersion", "modelName", "guid", "description", "author", "version", "copyright",
              "license", "generationTool", "generationDateAndTime", "variableNamingConvention"]:
        check(a, md[a], getattr(ref, a))
    check("numberOfEventIndicators", md["numberOfEventIndicators"] or 0, ref.numberOfEventIndicators)

    flags = ["modelIdentifier", "needsExecutionTool", "canBeInstantiatedOnlyOncePerProcess",
             "canNotUseMemoryManagementFunctions", "canGetAndSetFMUstate", "canSerializeFMUstate",
             "providesDirectionalDerivative"]
    for key, theirs, extra in [
        ("coSimulation", ref.coSimulation,
         ["canHandleVariableCommunicationStepSize", "canInterpolateInputs",
          "maxOutputDerivativeOrder", "canRunAsynchronuously"]),
        ("modelExchange", ref.modelExchange, []),
    ]:
        check(f"{key} present", md[key] is not None, theirs is not None)
        if md[key] is not None and theirs is not None:
            for f in flags + extra:
                check(f"{key}.{f}", md[key][f], getattr(theirs, f))
    if md["modelExchange"] and ref.modelExchange:
        check("modelExchange.completedIntegratorStepNotNeeded",
              not md["modelExchange"]["completedIntegratorStepNotNeeded"],
              ref.modelExchange.needsCompletedIntegratorStep)

    check("unit count", len(md["unitDefinitions"]), len(ref.unitDefinitions))
    for u, r in zip(md["unitDefinitions"], ref.unitDefinitions):
        w = f"unit {r.name}"
        check(f"{w} name", u["name"], r.name)
        check(f"{w} baseUnit present", u["baseUnit"] is not None, r.baseUnit is not None)
        if u["baseUnit"] and r.baseUnit:
            for e in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]:
                check(f"{w} {e}", u["baseUnit"][e], getattr(r.baseUnit, e))
            for e in ["factor", "offset"]:
                check(f"{w} {e}", u["baseUnit"][e], getattr(r.baseUnit, e), numeric=True)
        check(f"{w} displayUnit count", len(u["displayUnits"]), len(r.displayUnits))
        for d, rd in zip(u["displayUnits"], r.displayUnits):
            check(f"{w} displayUnit name", d["name"], rd.name)
            check(f"{w} displayUnit {rd.name} factor", d["factor"], rd.factor, numeric=True)
            check(f"{w} displayUnit {rd.name} offset", d["offset"], rd.offset, numeric=True)

    check("type count", len(md["typeDefinitions"]), len(ref.typeDefinitions))
    for t, r, x in zip(md["typeDefinitions"], ref.typeDefinitions, type_elements(path)):
        w = f"type {r.name}"
        for a in ["name", "type", "quantity", "unit", "displayUnit"]:
            check(f"{w} {a}", t[a], getattr(r, a))
        # fmpy reads the attributes of the <Real>/... element only: description via lxml
        check(f"{w} description", t["description"], x.get("description"))
        check(f"{w} relativeQuantity", bool(t["relativeQuantity"]), r.relativeQuantity)
        check(f"{w} unbounded", t["unbounded"], xml_bool(r.unbounded))
        for a in ["min", "max", "nominal"]:
            check(f"{w} {a}", t[a], getattr(r, a), numeric=True)
        check(f"{w} item count", len(t["items"]), len(r.items))
        for i, ri in zip(t["items"], r.items):
            check(f"{w} item name", i["name"], ri.name)
            check(f"{w} item {ri.name} value", i["value"], int(ri.value))
            check(f"{w} item {ri.name} description", i["description"], ri.description)

    check("log categories", [(c["name"], c["description"]) for c in md["logCategories"]],
          [(c.name, c.description) for c in ref.logCategories])

    de, rde = md["defaultExperiment"], ref.defaultExperiment
    check("defaultExperiment present", de is not None, rde is not None)
    if de and rde:
        for a in ["startTime", "stopTime", "tolerance", "stepSize"]:
            check(f"defaultExperiment.{a}", de[a], getattr(rde, a), numeric=True)

    variables = md["modelVariables"]
    index = {id(v): i + 1 for i, v in enumerate(ref.modelVariables)}
    elements = variable_elements(path)
    check("variable count", len(variables), len(ref.modelVariables))
    for v, eff, r, (sv, ty) in zip(variables, ours["effective"], ref.modelVariables, elements):
        w = f"variable {r.name}"
        for a in ["name", "valueReference", "description", "causality", "variability", "type",
                  "start", "quantity", "unit", "displayUnit"]:
            check(f"{w} {a}", v[a], getattr(r, a))
        check(f"{w} initial", eff["initial"], r.initial)
        check(f"{w} declaredType", v["declaredType"], r.declaredType.name if r.declaredType else None)
        for a in ["min", "max", "nominal"]:
            check(f"{w} {a}", v[a], getattr(r, a), numeric=True)
        check(f"{w} unbounded", bool(v["unbounded"]), r.unbounded)
        check(f"{w} derivative", v["derivative"], index[id(r.derivative)] if r.derivative else None)
        # not read by fmpy: compared with lxml
        check(f"{w} reinit", v["reinit"], xml_bool(ty.get("reinit")))
        check(f"{w} relativeQuantity", v["relativeQuantity"], xml_bool(ty.get("relativeQuantity")))
        check(f"{w} canHandleMultipleSetPerTimeInstant", v["canHandleMultipleSetPerTimeInstant"],
              xml_bool(sv.get("canHandleMultipleSetPerTimeInstant")))
        check(f"{w} line", v["line"], r.sourceline)
        # declared type applied
        dt = r.declaredType
        for a in ["quantity", "unit", "displayUnit"]:
            mine = getattr(r, a)
            check(f"{w} effective {a}", eff[a], mine if mine is not None else (getattr(dt, a) if dt else None))
        for a in ["min", "max", "nominal"]:
            mine = getattr(r, a)
            check(f"{w} effective {a}", eff[a], mine if mine is not None else (getattr(dt, a) if dt else None),
                  numeric=True)
        own_rq = xml_bool(ty.get("relativeQuantity"))
        check(f"{w} effective relativeQuantity", eff["relativeQuantity"],
              own_rq if own_rq is not None else bool(dt and dt.relativeQuantity))
        own_ub = xml_bool(ty.get("unbounded"))
        check(f"{w} effective unbounded", eff["unbounded"],
              own_ub if own_ub is not None else bool(dt and xml_bool(dt.unbounded)))

    for key, theirs in [("outputs", ref.outputs), ("derivatives", ref.derivatives),
                        ("initialUnknowns", ref.initialUnknowns)]:
        mine = md["modelStructure"][key]
        check(f"{key} count", len(mine), len(theirs))
        for u, r in zip(mine, theirs):
            w = f"{key} {u['index']}"
            check(f"{w} index", u["index"], index[id(r.variable)])
            check(f"{w} dependencies", u["dependencies"],
                  None if r.dependencies is None else [index[id(d)] for d in r.dependencies])
            check(f"{w} dependenciesKind", u["dependenciesKind"], r.dependenciesKind)
    return ours, diffs


@pytest.mark.parametrize("name", EXPECTED_FMUS)
def test_our_fmus(fmu_dir, name):
    ours, diffs = compare(fmu_dir / f"{name}.fmu")
    assert diffs == []
    assert ours["problems"] == []
    assert ours["modelDescription"]["modelVariables"], "read something"


def test_pythonfmu_fmu(tmp_path):
    script = tmp_path / "Gain.py"
    script.write_text(GAIN)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(tmp_path)],
                   check=True, capture_output=True)
    ours, diffs = compare(tmp_path / "Gain.fmu")
    assert diffs == []
    assert ours["problems"] == []
    assert "pythonfmu" in ours["modelDescription"]["generationTool"].lower()


def reorder_types(text, order):
    """The fixture with its SimpleTypes in `order` (list of indices)."""
    root = etree.fromstring(text.encode())
    td = root.find("TypeDefinitions")
    types = list(td)
    for t in types:
        td.remove(t)
    for i in order:
        td.append(types[i])
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8")


def simple_types(path):
    return [t.get("name") for t in etree.parse(str(path)).getroot().find("TypeDefinitions")]


@pytest.mark.parametrize("fixture", sorted(p.name for p in FIXTURES.glob("*.xml")))
def test_fixture(fixture):
    ours, diffs = compare(FIXTURES / fixture)
    assert diffs == []
    assert ours["problems"] == []


ORDERS = {
    "reversed": lambda n: list(reversed(range(n))),
    "enumerations_first": lambda n: [n - 2, n - 1] + list(range(n - 2)),
    "rotated": lambda n: list(range(3, n)) + list(range(3)),
    "interleaved": lambda n: list(range(0, n, 2)) + list(range(1, n, 2)),
}


@pytest.mark.parametrize("order", sorted(ORDERS))
def test_type_definitions_in_any_order(tmp_path, order):
    src = FIXTURES / "many_types.xml"
    n = len(simple_types(src))
    path = tmp_path / f"many_types_{order}.xml"
    path.write_bytes(reorder_types(src.read_text(), ORDERS[order](n)))
    assert simple_types(path) != simple_types(src)
    ours, diffs = compare(path)
    assert diffs == []
    assert ours["problems"] == []
    # what the master sees does not depend on the order
    eff = {e["name"]: e for e in ours["effective"]}
    assert eff["T"]["unit"] == "degC" and eff["T"]["displayUnit"] == "degF"
    assert (eff["T_min"]["min"], eff["T_min"]["max"]) == (0.0, 1e4)
    assert (eff["n"]["min"], eff["n"]["max"]) == (0.0, 5.0)


def test_fixture_packed_as_an_fmu(tmp_path):
    """The .fmu entry point (no binary: drape reports that as a problem and still reads)."""
    fmu = tmp_path / "ManyTypes.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(FIXTURES / "many_types.xml", "modelDescription.xml")
    ours, diffs = compare(fmu)
    assert diffs == []
    assert ours["problems"] == [
        "binary binaries/linux64/ManyTypes.so is missing (found: no binaries at all)"]


def test_comparison_can_fail():
    """The comparison sees a wrong attribute anywhere, inherited ones included."""
    path = FIXTURES / "many_types.xml"
    for edit, expected in [
        (lambda d: d["modelDescription"]["typeDefinitions"][6]["items"][2].update(name="Option 3"),
         "type Mode item name"),
        (lambda d: d["effective"][6].update(unit="m"), "variable g effective unit"),
        (lambda d: d["modelDescription"]["unitDefinitions"][1]["displayUnits"][0].update(offset=0),
         "unit degC displayUnit degF offset"),
        (lambda d: d["modelDescription"]["modelStructure"]["outputs"][0].update(dependencies=[2]),
         "outputs 4 dependencies"),
    ]:
        ours = drape_read(path)
        edit(ours)
        _, diffs = compare(path, ours)
        assert len(diffs) == 1 and diffs[0].startswith(expected), diffs


def test_fixture_passes_fmpys_strictest_validation():
    read_model_description(str(FIXTURES / "many_types.xml"), validate=True,
                           validate_variable_names=True, validate_model_structure=True)


BROKEN = [
    # (edit of many_types.xml, what fmpy's message says, what drape's says)
    (('<Real declaredType="Gravity" start="9.81" nominal="9.8"/>',
      '<Real declaredType="Gravity" start="9.81" nominal="9.8" unit="furlong"/>'),
     'The unit "furlong" of variable "g"', 'the unit "furlong" of variable "g"'),
    (('displayUnit="mK"', 'displayUnit="mC"'),
     'The display unit "mC" of variable "T_min"', 'the display unit "mC" of variable "T_min"'),
    (('<Real declaredType="Temperature" start="20"/>', '<Real declaredType="Temperature"/>'),
     'Variable "T" (line 69) has no start value', 'variable "T" (line 69) has no start value'),
    (('name="big" valueReference="6" causality="output" variability="discrete"',
      'name="big" valueReference="6" causality="output" variability="continuous"'),
     'variable "big" (line 94) is of type Integer', 'variable "big" (line 94) is Integer and cannot be continuous'),
    (('name="label"', 'name="mode"'),
     'The variable name "mode" (line 86) is not unique', 'variable name "mode" (line 86) is not unique'),
    (('name="level" valueReference="5" causality="output" variability="discrete"',
      'name="level" valueReference="5" causality="output" variability="discrete" initial="exact"'),
     'Variable "level" (line 88) has no start value', 'variable "level" (line 88) has no start value'),
    (('name="raw" valueReference="7" causality="calculatedParameter" variability="fixed" initial="approx"',
      'name="raw" valueReference="7" causality="calculatedParameter" variability="fixed" initial="exact"'),
     'causality="calculatedParameter" and variability="fixed" in variable "raw"',
     'variable "raw" (line 92): causality=calculatedParameter, variability=fixed, initial=exact'),
]


@pytest.mark.parametrize("edit,fmpy_says,drape_says", BROKEN, ids=[b[1][:30] for b in BROKEN])
def test_both_readers_reject_the_same_mistakes(tmp_path, edit, fmpy_says, drape_says):
    from fmpy.model_description import ValidationError
    text = (FIXTURES / "many_types.xml").read_text()
    assert edit[0] in text
    path = tmp_path / "broken.xml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(ValidationError) as e:
        read_model_description(str(path), validate=True, validate_variable_names=True)
    assert any(fmpy_says in p for p in e.value.problems), e.value.problems
    problems = drape_read(path)["problems"]
    assert any(drape_says in p for p in problems), problems


def test_both_readers_refuse_elements_out_of_schema_order(tmp_path):
    """TypeDefinitions before UnitDefinitions: fmpy's schema validation refuses it at the
    UnitDefinitions line; drape reads both but reports the order (FMI 2.0 §2.2.1)."""
    from fmpy.model_description import ValidationError
    text = (FIXTURES / "many_types.xml").read_text()
    a, b = text.index("  <UnitDefinitions>"), text.index("  <TypeDefinitions>")
    c = text.index("</TypeDefinitions>\n") + len("</TypeDefinitions>\n")
    path = tmp_path / "order.xml"
    path.write_text(text[:a] + text[b:c] + text[a:b] + text[c:])
    with pytest.raises(ValidationError) as e:
        read_model_description(str(path), validate=True)
    types_line = text[:a].count("\n") + 1  # where TypeDefinitions now starts
    units_line = types_line + text[b:c].count("\n")
    assert any(f"line {units_line}" in p and "'UnitDefinitions'" in p for p in e.value.problems), \
        e.value.problems
    ours = drape_read(path)
    assert ours["problems"] == [
        f"<UnitDefinitions> (line {units_line}) comes after <TypeDefinitions> (line {types_line}), "
        "but the schema of fmiModelDescription orders its elements ModelExchange, CoSimulation, "
        "UnitDefinitions, TypeDefinitions, LogCategories, DefaultExperiment, VendorAnnotations, "
        "ModelVariables, ModelStructure (FMI 2.0 §2.2.1)"], ours["problems"]
    # everything else is read as from the file in schema order
    assert len(ours["modelDescription"]["unitDefinitions"]) == 7
