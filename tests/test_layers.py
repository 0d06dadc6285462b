"""The library's layers: imports go from a layer to the layers below it, never up or sideways.

The order is the one of ``book/design.md``; the harmonic balance and the time
integration are siblings and must not import each other.
"""

import ast
from pathlib import Path

import driveline

PKG = Path(driveline.__file__).parent

#: module -> layer (low to high); a module imports only from layers <= its own
LAYERS = {
    "_paths": 0, "_validate": 0,
    "_kernels": 1, "params": 1, "smoothing": 1, "system": 1, "assembly": 1, "systemfile": 1,
    "response": 2,
    "_newton": 3, "_stability": 3, "linear": 3, "continuation": 3, "parallel": 3,
    "hbm": 4, "ns": 4, "exact": 4,
    "claims": 5, "cache": 5, "regression": 5, "rattle": 5,
    "studies": 6,
    "plotting": 7, "report": 7, "tables": 7,
    "cli": 8, "__main__": 8, "__init__": 8, "spectra": 8,
}
SIBLINGS = {frozenset({"hbm", "ns"}), frozenset({"hbm", "exact"}), frozenset({"ns", "exact"})}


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


def test_every_module_has_a_layer():
    mods = {module_of(f) for f in PKG.rglob("*.py")}
    assert mods <= set(LAYERS), sorted(mods - set(LAYERS))


def test_imports_go_down_the_layers():
    bad = []
    for f in PKG.rglob("*.py"):
        me = module_of(f)
        for dep in internal_imports(f):
            if dep == me or dep not in LAYERS:
                continue
            if LAYERS[dep] > LAYERS[me] or frozenset({me, dep}) in SIBLINGS:
                bad.append(f"{f.relative_to(PKG)} imports {dep}")
    assert not bad, bad


def test_the_time_integrator_does_not_sit_on_the_harmonic_balance():
    assert "hbm" not in internal_imports(PKG / "ns.py")
    assert "ns" not in internal_imports(PKG / "hbm.py")
