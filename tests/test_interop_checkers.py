"""Every packaged FMU passes two independent FMI 2.0 checkers, and ships its documentation.

* fmpy.validation.validate_fmu (fmpy, pinned in tests/requirements.txt): no problem at all;
* `fmutool -input X.fmu -check` (fmu-manipulation-toolbox, pinned): exit code 0 and no
  ERROR line (XSD conformity + FMI-2 semantic checks);
* documentation/index.html inside each .fmu lists every variable of modelDescription.xml
  with its causality, unit and start value, and cites the paper's equations.

A corrupted copy of an FMU must make both checkers complain (so "no problem" means something).
"""
import html.parser
import pathlib
import re
import subprocess
import sys
import zipfile

import fmpy
import pytest
from fmpy.validation import validate_fmu

from conftest import EXPECTED_FMUS, FMU_DIR, fmu_path

FMUTOOL = pathlib.Path(sys.executable).parent / "fmutool"
# every FMU that `cargo xtask fmus` packaged, plus the expected ones (a missing one fails)
ALL_FMUS = sorted(set(EXPECTED_FMUS) | {p.stem for p in FMU_DIR.glob("*.fmu")})
# the FMUs of the AUV system implement the paper (PassThrough is a benchmark FMU)
PAPER_FMUS = ["Vehicle", "SensorSuite", "EstimatorController", "Planner"]


def fmutool_check(path):
    if not FMUTOOL.exists():
        pytest.fail(f"{FMUTOOL} not found: pip install -r tests/requirements.txt "
                    "(fmu-manipulation-toolbox)")
    r = subprocess.run([str(FMUTOOL), "-input", str(path), "-check"],
                       capture_output=True, text=True, timeout=120)
    text = r.stdout + r.stderr
    errors = [line for line in text.splitlines() if line.startswith("ERROR")]
    return r.returncode, errors, text


@pytest.mark.parametrize("name", ALL_FMUS)
def test_fmpy_validate_fmu_reports_no_problem(fmu_dir, name):
    assert validate_fmu(fmu_path(name)) == []


@pytest.mark.parametrize("name", ALL_FMUS)
def test_fmutool_check_reports_no_error(fmu_dir, name):
    rc, errors, text = fmutool_check(fmu_path(name))
    assert rc == 0 and errors == [], text
    assert "This FMU seems to be compliant with FMI-2.0." in text, text
    assert "No semantic error against the FMI-2 standard." in text, text


def test_both_checkers_catch_a_corrupted_fmu(fmu_dir, tmp_path):
    bad = tmp_path / "Vehicle.fmu"
    with zipfile.ZipFile(fmu_path("Vehicle")) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                # the first output becomes a variable of unknown causality
                data = data.replace(b'causality="output"', b'causality="outptu"', 1)
            dst.writestr(item, data)
    assert any("outptu" in p for p in validate_fmu(str(bad)))
    rc, errors, text = fmutool_check(bad)
    assert rc != 0 and any("outptu" in e for e in errors), text


class _Tables(html.parser.HTMLParser):
    """Collects the rows of every <table> as lists of cell texts."""

    def __init__(self):
        super().__init__()
        self.rows, self._row, self._cell = [], None, None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


@pytest.mark.parametrize("name", ALL_FMUS)
def test_documentation_inside_the_fmu_lists_every_variable(fmu_dir, name):
    with zipfile.ZipFile(fmu_path(name)) as z:
        assert "documentation/index.html" in z.namelist()
        page = z.read("documentation/index.html").decode("utf-8")
    parser = _Tables()
    parser.feed(page)
    header = next(r for r in parser.rows if r and r[0] == "name")
    rows = {r[0]: dict(zip(header, r)) for r in parser.rows if r and r[0] != "name"}
    md = fmpy.read_model_description(fmu_path(name))
    for v in md.modelVariables:
        assert v.name in rows, f"{name}: {v.name} missing from documentation/index.html"
        row = rows[v.name]
        assert row["causality"] == v.causality, (name, v.name)
        assert row["unit"] == (v.unit or ""), (name, v.name, row["unit"], v.unit)
        if v.start is not None and v.type == "Real":
            assert float(row["start"]) == float(v.start), (name, v.name, row["start"], v.start)
    assert len(rows) == len(md.modelVariables)
    assert "<h2>Equations</h2>" in page
    if name in PAPER_FMUS:
        assert re.search(r"\beqs? \d+", page), f"{name}: no equation of the paper cited"


@pytest.mark.parametrize("name", EXPECTED_FMUS)
def test_documentation_inside_the_fmi3_fmu_lists_its_own_variables(fmu_dir, name):
    """The FMI 3.0 build's page is its own: every variable of its modelDescription.xml but the
    independent `time`, with the FMI 3.0 value reference, type (Float64…, arrays with the
    structural parameter that sizes them) and causality, and the instantiationToken."""
    path = str(FMU_DIR / "fmi3" / f"{name}.fmu")
    with zipfile.ZipFile(path) as z:
        page = z.read("documentation/index.html").decode("utf-8")
    parser = _Tables()
    parser.feed(page)
    header = next(r for r in parser.rows if r and r[0] == "name")
    rows = {r[0]: dict(zip(header, r)) for r in parser.rows if r and r[0] != "name"}
    md = fmpy.read_model_description(path)
    assert md.guid in page and "FMI 3.0" in page
    by_vr = {v.valueReference: v for v in md.modelVariables}
    variables = [v for v in md.modelVariables if v.causality != "independent"]
    for v in variables:
        assert v.name in rows, f"{name}: {v.name} missing from the FMI 3.0 page"
        row = rows[v.name]
        assert int(row["vr"]) == v.valueReference, (name, v.name)
        assert row["causality"] == v.causality, (name, v.name)
        want = v.type
        if v.dimensions:
            want += "[" + ",".join(by_vr[d.valueReference].name for d in v.dimensions) + "]"
        assert row["type"].split(" ")[0] == want, (name, v.name, row["type"], want)
    assert len(rows) == len(variables)
