"""The library's layers: imports go from a layer to the layers at or below it, never up, never
between the solvers. The order is the table in ``book/design.md`` (its one statement)."""

import ast
import re
from pathlib import Path

import driveline
from driveline import REPO_ROOT

PKG = Path(driveline.__file__).parent
SOLVERS = ("hbm", "ns", "exact")


def layers() -> dict[str, int]:
    """module -> layer, read from the table of book/design.md."""
    text = (REPO_ROOT / "book" / "design.md").read_text()
    section = text.split("## The layers", 1)[1].split("\n## ", 1)[0]
    out = {}
    for line in section.splitlines():
        m = re.match(r"\|\s*(\d+)\s*\|([^|]*)\|", line)
        if m:
            for mod in re.findall(r"`([^`]+)`", m.group(2)):
                out[mod] = int(m.group(1))
    return out


def internal_imports(path: Path) -> set[str]:
    """The top-level driveline modules a file imports (relative or absolute)."""
    tree = ast.parse(path.read_text())
    depth = len(path.relative_to(PKG).parts) - 1  # 0 for driveline/x.py, 1 for driveline/studies/x.py
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                up = node.level - 1 - depth  # how far above driveline/ the import reaches
                base = (node.module or "").split(".")
                if up < 0:  # inside a subpackage: a sibling of the file
                    out.add(path.relative_to(PKG).parts[0])
                    continue
                if node.module:
                    out.add(base[0])
                else:
                    out.update(a.name for a in node.names)
            elif node.module and node.module.startswith("driveline"):
                parts = node.module.split(".")
                out.add(parts[1] if len(parts) > 1 else "__init__")
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("driveline."):
                    out.add(a.name.split(".")[1])
    return out


def module_of(path: Path) -> str:
    rel = path.relative_to(PKG).parts
    return rel[0] if len(rel) > 1 else path.stem


def test_the_table_is_read():
    table = layers()
    assert table["paths"] == 0 and table["cli"] > table["studies"] > table["hbm"] > table["response"]
    assert {table[s] for s in SOLVERS} == {table["hbm"]}


def test_every_module_has_a_layer():
    mods = {module_of(f) for f in PKG.rglob("*.py")}
    assert mods <= set(layers()), sorted(mods - set(layers()))
    assert set(layers()) <= mods, f"the table names modules that do not exist: {sorted(set(layers()) - mods)}"


def test_imports_go_down_the_layers():
    table = layers()
    bad = []
    for f in PKG.rglob("*.py"):
        me = module_of(f)
        for dep in internal_imports(f):
            if dep == me or dep not in table:
                continue
            if table[dep] > table[me] or (me in SOLVERS and dep in SOLVERS):
                bad.append(f"{f.relative_to(PKG)} imports {dep}")
    assert not bad, bad


def test_the_solvers_do_not_import_each_other():
    for s in SOLVERS:
        files = (PKG / s).rglob("*.py") if (PKG / s).is_dir() else [PKG / f"{s}.py"]
        for f in files:
            assert not internal_imports(f) & (set(SOLVERS) - {s}), f


def test_studies_import_no_private_name_of_another_module():
    """A study calls public functions only (the numerics live in the solvers)."""
    bad = []
    for f in (PKG / "studies").glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level >= 2 or (
                    isinstance(node, ast.ImportFrom) and (node.module or "").startswith("driveline")):
                bad += [f"{f.name}: {node.module}.{a.name}" for a in node.names if a.name.startswith("_")]
                if any(part.startswith("_") for part in (node.module or "").split(".")):
                    bad.append(f"{f.name}: {node.module}")
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.attr.startswith("_") \
                    and node.value.id in ("hbm", "ns", "exact", "continuation", "response", "parallel", "rattle"):
                bad.append(f"{f.name}: {node.value.id}.{node.attr}")
    assert not bad, bad
