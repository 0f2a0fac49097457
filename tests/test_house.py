"""House rule for Python: no two modules of the repository import each other.

Every `import` and `from … import` counts, at module level or inside a function (a deferred import
is still a dependency). Rust's counterpart is xtask/tests/house.rs.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SKIP = {".venv", "target", "node_modules", ".git", "__pycache__"}


def python_files(root: Path = ROOT) -> list[Path]:
    out = []
    for p in root.rglob("*.py"):
        if not SKIP.intersection(p.relative_to(root).parts):
            out.append(p)
    return out


def module_name(path: Path) -> tuple[str, Path]:
    """Dotted name of a file within its package, and the directory that holds the top package."""
    parts = [path.stem] if path.stem != "__init__" else []
    d = path.parent
    while (d / "__init__.py").is_file():
        parts.insert(0, d.name)
        d = d.parent
    return ".".join(parts), d


def imports(path: Path) -> set[str]:
    """Absolute dotted names a file imports (a `from X import y` yields X and X.y)."""
    name, _ = module_name(path)
    package = name if path.stem == "__init__" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".") if package else []
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.add(mod)
            found.update(f"{mod}.{a.name}" if mod else a.name for a in node.names)
    return found


def import_graph(files: list[Path]) -> dict[Path, set[Path]]:
    # One namespace per directory that holds top-level modules (each is its own sys.path entry).
    by_name: dict[tuple[Path, str], Path] = {}
    for f in files:
        name, top = module_name(f)
        by_name[(top, name)] = f
    graph: dict[Path, set[Path]] = {}
    for f in files:
        _, top = module_name(f)
        graph[f] = {by_name[(top, m)] for m in imports(f) if (top, m) in by_name} - {f}
    return graph


def mutual_pairs(graph: dict[Path, set[Path]]) -> list[tuple[Path, Path]]:
    return sorted((a, b) for a, ts in graph.items() for b in ts if str(a) < str(b) and a in graph.get(b, ()))


def test_no_two_python_modules_import_each_other():
    files = python_files()
    assert len(files) > 20, f"only {len(files)} Python files found under {ROOT}"
    pairs = mutual_pairs(import_graph(files))
    rel = lambda p: str(p.relative_to(ROOT))  # noqa: E731
    assert not pairs, "modules that import each other:\n  " + "\n  ".join(f"{rel(a)} <-> {rel(b)}" for a, b in pairs)


def test_a_deferred_import_cycle_is_found(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("from .common import E\n\ndef f():\n    from .b import g\n    return g()\n")
    (pkg / "b.py").write_text("from . import a\n\ndef g():\n    return a\n")
    (pkg / "common.py").write_text("class E(Exception):\n    pass\n")
    (tmp_path / "script.py").write_text("import pkg.b\n")
    graph = import_graph(python_files(tmp_path))
    assert mutual_pairs(graph) == [(pkg / "a.py", pkg / "b.py")]
    assert graph[tmp_path / "script.py"] == {pkg / "b.py"}
