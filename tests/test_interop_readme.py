"""The README's "Using the FMUs elsewhere" section: its links resolve and its exact fmpy and
libcosimpy commands run (output files redirected to a temporary directory)."""
import re
import subprocess
import sys

import pytest

from conftest import EXPECTED_FMUS, ROOT

README = ROOT / "README.md"
OUTPUTS = ["auv_survey.ssp", "lc.csv", "out.csv", "step.png"]


def section(title):
    text = README.read_text()
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def blocks(text, lang):
    return re.findall(rf"```{lang}\n(.*?)```", text, re.S)


def redirect(code, tmp_path):
    code = code.replace(".venv/bin/python", sys.executable)
    for name in OUTPUTS:
        code = re.sub(rf"(?<![\w/.-]){re.escape(name)}", str(tmp_path / name), code)
    return code


def test_readme_links_each_fmus_documentation(fmu_dir):
    text = section("Using the FMUs elsewhere")
    links = re.findall(r"\]\((target/fmus/[^)]+)\)", text)
    assert sorted(links) == sorted(f"target/fmus/{n}/documentation/index.html" for n in EXPECTED_FMUS)
    for link in links:
        assert (ROOT / link).is_file(), link


def test_readme_fmpy_commands_run(fmu_dir, tmp_path):
    text = section("Using the FMUs elsewhere")
    fmpy_part = text[text.index("**fmpy**"):text.index("**libcosim**")]
    (sh,) = blocks(fmpy_part, "sh")
    for line in sh.strip().splitlines():
        cmd = redirect(line.split("  #")[0], tmp_path)
        subprocess.run(cmd, shell=True, cwd=ROOT, check=True, capture_output=True, timeout=120)
    assert (tmp_path / "step.png").stat().st_size > 10_000
    assert len((tmp_path / "out.csv").read_text().splitlines()) == 3002
    (py,) = blocks(fmpy_part, "python")
    subprocess.run([sys.executable, "-c", py], cwd=ROOT, check=True, capture_output=True)


def test_readme_libcosimpy_commands_run(fmu_dir, tmp_path):
    pytest.importorskip("libcosimpy", reason="libcosimpy is not installed (no wheel)")
    text = section("Using the FMUs elsewhere")
    lc_part = text[text.index("**libcosim**"):text.index("**OMSimulator**")]
    (sh,) = blocks(lc_part, "sh")
    for line in sh.strip().splitlines():
        subprocess.run(redirect(line, tmp_path), shell=True, cwd=ROOT, check=True,
                       capture_output=True, timeout=300)
    assert len((tmp_path / "lc.csv").read_text().splitlines()) == 3001
    (py,) = blocks(lc_part, "python")
    r = subprocess.run([sys.executable, "-c", redirect(py, tmp_path)], cwd=ROOT, check=True,
                       capture_output=True, text=True, timeout=300)
    (z,) = [float(line.strip("[]")) for line in r.stdout.splitlines()
            if re.fullmatch(r"\[[-+0-9.e]+\]", line)]
    last = (tmp_path / "lc.csv").read_text().splitlines()[-1].split(",")
    header = (tmp_path / "lc.csv").read_text().splitlines()[0].split(",")
    assert z == float(last[header.index("vehicle.z")])
