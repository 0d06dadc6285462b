"""Experiment: the Table 3, Table 4 and why studies with the Newton line search limited to fewer trial steps.

Every Newton solve of the harmonic balance halves a step that does not reduce
the residual (Armijo), trying at most 30 steps with the sampled AFT (the
exact projection's arclength corrector and the homotopy's 4). The paper states no line search,
and the book does not vary this limit. This script computes the studies of
the chapters asked for (default: table3, table4, why) with every call of
``driveline._newton._newton`` given at most ``LIMIT`` trial steps, in this
process (one worker) from a new, empty results cache, writes their files to
``data/runs/line_search_<LIMIT>/`` (never over the committed reference), and
prints, for every claim of those chapters, its status in ``data/results/``
and at the limit, with the Table 3 map's accomplished cells and the why
chapter's stops. With ``LIMIT`` 30 (the library's, `_newton.MAX_HALVINGS`) nothing differs: the
check of the harness. The design page's table ("The Newton line search bears
on verdicts") comes from runs at 8 and 4 (about 5-7 minutes each here).

Run: ``.venv/bin/python experiments/line_search_limit.py LIMIT [CHAPTER ...]``
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

USAGE = "usage: line_search_limit.py LIMIT [CHAPTER ...]  (LIMIT: an integer >= 1; chapters: table3 table4 why)"


def main(argv: list[str]) -> int:
    if not argv or not argv[0].isdigit() or int(argv[0]) < 1:
        print(USAGE, file=sys.stderr)
        return 2
    limit, names = int(argv[0]), argv[1:] or ["table3", "table4", "why"]
    from driveline.paths import DATA_DIR

    out = DATA_DIR / "runs" / f"line_search_{limit}"
    out.mkdir(parents=True, exist_ok=True)
    os.environ.update({"DRIVELINE_WORKERS": "1", "DRIVELINE_CACHE": "1", "DRIVELINE_CACHE_DIR": tempfile.mkdtemp(),
                       "DRIVELINE_RESULTS_DIR": str(out)})
    import pandas as pd

    import driveline._newton as newton_module
    from driveline import regression
    from driveline.studies.registry import chapters

    unlimited = newton_module._newton

    def limited(fun, x0, tol, max_iter, max_halvings, record=None):
        return unlimited(fun, x0, tol, max_iter, min(max_halvings, limit), record)

    newton_module._newton = limited
    ref = DATA_DIR / "results"
    for c in chapters(names):
        t0 = time.perf_counter()
        study = c.study()
        study.write()
        print(f"{c.name}: computed in {time.perf_counter() - t0:.0f} s", flush=True)
        old, new = pd.read_csv(ref / f"{c.name}_claims.csv"), study.claims.set_index("claim")
        for _, a in old.iterrows():   # each committed claim beside its namesake at the limit
            b = new.loc[a["claim"]] if a["claim"] in new.index else None
            if b is None:
                print(f"  {a['claim']}: {a['status']} -> (not made at this limit)")
                continue
            print(f"  {a['claim']}: {a['status']} -> {b['status']}" + ("" if a["ours"] == b["ours"] else f"  ({b['ours'][:160]})"))
        if "map" in study.frames:
            cells = study.frames["map"]["accomplished"]
            print(f"  map: {int(cells.sum())} of {len(cells)} cells accomplished "
                  f"({int(pd.read_csv(ref / f'{c.name}_map.csv')['accomplished'].sum())} in data/results)")
        if "stops" in study.frames:
            print(f"  stops: {len(study.frames['stops'])} ({len(pd.read_csv(ref / f'{c.name}_stops.csv'))} in data/results)")
        written = set(study.files().values()) | {f"{c.name}_settings.json"}
        differ = {k: v for k, v in regression.compare_dirs(out, ref).items() if k in written}
        print(f"  files that differ from data/results: {len(differ)} of {len(written)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
