"""docs/orchestrator.md's two feature tables (every FMI 2.0 and SSP 1.0 feature, supported or
refused) stay true: no row says a feature is ignored, and every test a row cites exists.

A cited test is a backticked snake_case name (optionally `file.rs::name` or `path::name`);
it must be a `fn name` in a Rust file or a `def name` in a Python file of the repository. A
backticked `prefix_*` names a family of tests; at least one must exist.
"""
import pathlib
import re

from conftest import ROOT

DOC = ROOT / "docs" / "orchestrator.md"
TABLES = ("| FMI 2.0 feature |", "| SSP 1.0 feature |")


def table_rows(text, header):
    lines = text.splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith(header))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split(" | ")])
    return rows


def sources():
    out = []
    for pattern in ("**/*.rs", "**/*.py"):
        for p in ROOT.glob(pattern):
            parts = p.relative_to(ROOT).parts
            if parts[0] in ("target", ".venv", ".git") or "fuzz" in parts[:2]:
                continue
            out.append(p.read_text(errors="replace"))
    return "\n".join(out)


def cited_tests(cell):
    names = []
    for token in re.findall(r"`([^`]+)`", cell):
        name = token.split("::")[-1]
        if re.fullmatch(r"[a-z][a-z0-9_]*\*?", name) and "_" in name:
            names.append(name)
    return names


def test_no_feature_is_ignored_and_every_cited_test_exists():
    text = DOC.read_text()
    code = sources()
    defined = set(re.findall(r"\bfn ([a-z][a-z0-9_]*)", code))
    defined |= set(re.findall(r"\bdef ([a-z][a-z0-9_]*)", code))
    checked = 0
    for header in TABLES:
        rows = table_rows(text, header)
        assert len(rows) > 20, f"{header}: {len(rows)} rows"
        for row in rows:
            feature, what = row[0], row[1]
            assert not re.search(r"\bignor", what, re.I), f"{feature}: {what}"
            tests = cited_tests(row[-1])
            if row[-1] == "—":
                # Only features a master need not call, or cannot check, go untested.
                assert re.search(r"not called|not checked", what), f"{feature}: no test"
                continue
            for name in tests:
                if name.endswith("*"):
                    assert any(d.startswith(name[:-1]) for d in defined), f"{feature}: {name}"
                else:
                    assert name in defined, f"{feature}: cited test {name} does not exist"
                checked += 1
    assert checked > 40
