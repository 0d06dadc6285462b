"""``python -m driveline``: list, run, book, check.

  list         every figure and table: notebook, library entry point, results, tests
               (--markdown: the README's table)
  run NAME     execute one chapter notebook; it writes its results to data/results/
  book         regenerate everything and build the site (book/_build/html)
  check        regenerate every result into a temporary folder (a new, empty cache) and compare
               with data/results/; exit 1 with a readable diff on a regression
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

from ._paths import DATA_DIR, REPO_ROOT
from .studies.registry import REGISTRY, chapter

BOOK = REPO_ROOT / "book"


def _progress(items, desc: str):
    if sys.stderr.isatty():
        from tqdm import tqdm

        return tqdm(items, desc=desc, file=sys.stderr)
    return items


def _execute(name: str, env: dict[str, str]) -> None:
    import nbformat
    from nbclient import NotebookClient

    path = BOOK / f"{chapter(name).notebook}.ipynb"
    nb = nbformat.read(path, as_version=4)
    old = dict(os.environ)
    os.environ.update(env)
    try:
        NotebookClient(nb, timeout=1800, kernel_name="python3",
                       resources={"metadata": {"path": str(BOOK)}}).execute()
    finally:
        os.environ.clear()
        os.environ.update(old)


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
    sub.add_parser("book", help="regenerate everything and build the site")
    sub.add_parser("check", help="regenerate and compare with data/results/")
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
        _execute(args.name, {})
        print(f"{args.name}: results written to {DATA_DIR / 'results'}")
        return 0
    if args.cmd == "map":
        return _map(args)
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
    from . import plotting
    import matplotlib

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
