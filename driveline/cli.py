"""``python -m driveline``: list, run, book, check.

  list         every figure and table: notebook, library entry point, results, tests
               (--markdown: the README's table)
  run NAME     execute one chapter notebook; it writes its results to data/results/
               -p NAME=VALUE (repeatable): with other values of the chapter's parameters
               cell; the results and the executed notebook go to data/runs/<chapter>_<NAME>=<VALUE>/,
               never over the committed reference
  book         regenerate everything and build the site (book/_build/html)
  check        regenerate every result into a temporary folder (a new, empty cache) and compare
               with data/results/; exit 1 with a readable diff on a regression
  readme       redraw the README's picture (docs/fig08.png, from data/results/) and its table
  map FILE     the rattle map of a system file over frequency (or engine speed) and torque:
               writes <out>/<stem>_map.csv and .png; resumes an interrupted map

Progress bars are shown only when standard error is a terminal.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from .paths import DATA_DIR, REPO_ROOT
from .studies.registry import REGISTRY, chapter

BOOK = REPO_ROOT / "book"


def _progress(items, desc: str):
    if sys.stderr.isatty():
        from tqdm import tqdm

        return tqdm(items, desc=desc, file=sys.stderr)
    return items


RUNS = DATA_DIR / "runs"


def parameters_cell(nb) -> tuple[int, dict[str, object]]:
    """The index of a notebook's cell tagged ``parameters`` and the values it assigns."""
    import ast

    for i, c in enumerate(nb.cells):
        if c.cell_type == "code" and "parameters" in c.metadata.get("tags", []):
            values = {}
            for node in ast.parse(c.source).body:
                if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
                    values[node.targets[0].id] = ast.literal_eval(node.value)
            return i, values
    raise ValueError("the notebook has no cell tagged 'parameters'")


def parse_parameters(name: str, items: list[str]) -> dict[str, object]:
    """``["harmonics=8", ...]`` as values, checked against the chapter's parameters cell."""
    import ast

    import nbformat

    _, known = parameters_cell(nbformat.read(BOOK / f"{chapter(name).notebook}.ipynb", as_version=4))
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"-p must be NAME=VALUE, got {item!r}")
        if key not in known:
            raise ValueError(f"-p {key}: {name} has no parameter {key!r}; its parameters: "
                             + (", ".join(f"{k} (now {v!r})" for k, v in known.items()) or "none"))
        try:
            value = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            value = text  # a bare word is a string
        if known[key] is not None and not isinstance(value, type(known[key])) and not (
                isinstance(known[key], float) and isinstance(value, int)):
            raise ValueError(f"-p {key} must be like its value in the notebook ({known[key]!r}: "
                             f"{type(known[key]).__name__}), got {text!r}")
        out[key] = value
    return out


def run_folder(name: str, values: dict[str, object]) -> Path:
    """Where a run with other parameters writes: ``data/runs/<name>_<k>=<v>...``."""
    import re

    tag = "_".join(f"{k}={re.sub(r'[^A-Za-z0-9.+-]+', '-', repr(v)).strip('-')}" for k, v in sorted(values.items()))
    return RUNS / f"{name}_{tag}"


def _execute(name: str, env: dict[str, str], values: dict[str, object] | None = None,
             save: Path | None = None) -> None:
    import nbformat
    from nbclient import NotebookClient

    path = BOOK / f"{chapter(name).notebook}.ipynb"
    nb = nbformat.read(path, as_version=4)
    if values:
        i, _ = parameters_cell(nb)
        cell = nbformat.v4.new_code_cell("# injected by python -m driveline run -p\n"
                                         + "\n".join(f"{k} = {v!r}" for k, v in values.items()))
        cell.metadata["tags"] = ["injected-parameters"]
        nb.cells.insert(i + 1, cell)
    old = dict(os.environ)
    os.environ.update(env)
    try:
        NotebookClient(nb, timeout=1800, kernel_name="python3",
                       resources={"metadata": {"path": str(BOOK)}}).execute()
    finally:
        os.environ.clear()
        os.environ.update(old)
        if save is not None:
            nbformat.write(nb, save)


def _unknown(name: str) -> int:
    print(f"unknown name {name!r}; valid names: {', '.join(c.name for c in REGISTRY)}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m driveline", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    ls = sub.add_parser("list", help="every figure and table with its notebook, function, results, tests")
    ls.add_argument("--markdown", action="store_true", help="print the README's table")
    run = sub.add_parser("run", help="execute one chapter notebook and write its results")
    run.add_argument("name", help="e.g. fig07 (see: list)")
    run.add_argument("-p", "--parameter", action="append", default=[], metavar="NAME=VALUE",
                     help="a value of the chapter's parameters cell, e.g. harmonics=8 (repeatable); the "
                     "results go to data/runs/, never over data/results/")
    sub.add_parser("book", help="regenerate everything and build the site")
    sub.add_parser("check", help="regenerate and compare with data/results/")
    sub.add_parser("readme", help="redraw the README's picture and table from data/results/ and the registry")
    mp = sub.add_parser("map", help="the rattle map of a system file (TOML)",
                        description="The rattle map of a system file: regime, impacts, peak force and rattle "
                        "index on a grid of frequency and torque. Axes are 'lo:hi:n' (n values, ends included).")
    mp.add_argument("file", help="the system file, e.g. data/paper/driveline.toml")
    fx = mp.add_mutually_exclusive_group(required=True)
    fx.add_argument("--omega-bar", help="the frequency axis, omega / (2 pi f_ref), e.g. 0.5:1.5:41")
    fx.add_argument("--speed-rpm", help="the engine-speed axis [rpm] (needs firing_per_rev in [system])")
    mp.add_argument("--amplitude", help="the axis of the load's harmonic amplitude [N m], e.g. 0:400:21")
    mp.add_argument("--mean", help="the axis of the load's mean torque [N m]")
    mp.add_argument("--order", type=int, help="which order's amplitude --amplitude sets (default the lowest)")
    mp.add_argument("--at", help="which load (by the name of its inertia; default the first)")
    mp.add_argument("--element", help="which mesh or clearance the map follows (default the first backlash)")
    mp.add_argument("--method", default="auto", help="auto (default), exact or ns")
    mp.add_argument("--workers", type=int, help="local worker processes (default $DRIVELINE_WORKERS or every core)")
    mp.add_argument("--dask", metavar="ADDRESS", help="run on a Dask scheduler ('local' starts a LocalCluster)")
    mp.add_argument("--out", default=".", help="the folder for <stem>_map.csv and <stem>_map.png (default .)")
    mp.add_argument("--fresh", action="store_true",
                    help="discard an interrupted map of this file instead of resuming it")
    args = ap.parse_args(argv)

    if args.cmd == "list":
        from .studies.registry import frame, markdown_table

        print(markdown_table() if args.markdown else frame().to_string(index=False))
        return 0
    if args.cmd == "run":
        if args.name not in {c.name for c in REGISTRY}:
            return _unknown(args.name)
        if not args.parameter:
            _execute(args.name, {})
            print(f"{args.name}: results written to {DATA_DIR / 'results'}")
            return 0
        try:
            values = parse_parameters(args.name, args.parameter)
        except ValueError as exc:
            print(f"python -m driveline run: {exc}", file=sys.stderr)
            return 2
        out = run_folder(args.name, values)
        out.mkdir(parents=True, exist_ok=True)
        _execute(args.name, {"DRIVELINE_RESULTS_DIR": str(out)}, values,
                 save=out / f"{chapter(args.name).notebook}.ipynb")
        print(f"{args.name} with {', '.join(f'{k} = {v!r}' for k, v in values.items())}: results and the "
              f"executed notebook written to {out}")
        return 0
    if args.cmd == "map":
        return _map(args)
    if args.cmd == "readme":
        from .report import readme_figure, write_readme_table

        print(f"picture: {readme_figure()}; table {'updated' if write_readme_table() else 'unchanged'}")
        return 0
    if args.cmd == "book":
        jb = Path(sys.executable).with_name("jupyter-book")
        return subprocess.call([str(jb), "build", str(BOOK), "--all", "--warningiserror", "--nitpick",
                                "--keep-going"])
    # check
    from .regression import compare_dirs

    with tempfile.TemporaryDirectory() as tmp, tempfile.TemporaryDirectory() as cache:
        # a new, empty cache: every result is computed from scratch, once
        env = {"DRIVELINE_RESULTS_DIR": tmp, "DRIVELINE_CACHE": "1", "DRIVELINE_CACHE_DIR": cache}
        for name in _progress([c.name for c in REGISTRY], "regenerating"):
            _execute(name, env)
        diffs = compare_dirs(tmp, DATA_DIR / "results")
    if not diffs:
        print(f"all {len(REGISTRY)} chapters regenerate to data/results/ (and so to the report)")
        return 0
    print("regressions against data/results/:", file=sys.stderr)
    for f, lines in diffs.items():
        print(f"  {f}", file=sys.stderr)
        for line in lines:
            print(f"    {line}", file=sys.stderr)
    return 1


def _map(args: argparse.Namespace) -> int:
    """``python -m driveline map``: read the file (nothing is written when it is bad), compute, write."""
    from . import parallel, rattle
    from .systemfile import SystemFileError, load_assembly

    try:
        assembly = load_assembly(args.file)
        if args.amplitude is None and args.mean is None:
            raise ValueError("--amplitude or --mean must be given (the torque axis), got neither")
        axes = {k: rattle.grid_axis(k, getattr(args, k)) for k in ("omega_bar", "speed_rpm", "amplitude", "mean")}
        rattle._method_for(assembly.build(), args.method)
    except (SystemFileError, FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    stem = Path(args.file).stem
    csv = out / f"{stem}_map.csv"
    if args.fresh:
        rattle._journal(csv).unlink(missing_ok=True)
    bar = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=None, desc=f"map of {stem}", unit="pt", file=sys.stderr)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.total = total
            bar.n = done
            bar.refresh()

    try:
        if args.dask:
            ctx = parallel.dask_executor(None if args.dask == "local" else args.dask, args.workers)
        else:
            ctx = parallel.local_executor(args.workers)
        with ctx as ex:
            res = rattle.rattle_map(assembly, axes["omega_bar"], axes["speed_rpm"], axes["amplitude"], axes["mean"],
                                    order=args.order, at=args.at, element=args.element, method=args.method,
                                    executor=ex, csv=csv,
                                    progress=progress)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        if bar is not None:
            bar.close()
    import matplotlib

    from . import plotting

    matplotlib.use("Agg")
    x = "speed_rpm" if args.speed_rpm else "omega_bar"
    fig = plotting.rattle_map(res.frame, x=x, title=assembly.name)
    png = out / f"{stem}_map.png"
    fig.savefig(png, dpi=150)
    n = len(res.frame)
    print(f"{stem}: {n} points ({res.resumed} rows resumed, {res.computed} computed, method "
          f"{res.settings['method']}): {res.message}")
    print(f"  {csv}  (units in the column names; the grid and settings in {csv.with_suffix('.json').name})")
    print(f"  {png}")
    print(f"  rattle index: {rattle.RATTLE_INDEX}")
    return 0 if res.success else 1
