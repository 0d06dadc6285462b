"""The regeneration check passes on results computed for another vector width: a few chapters (the model's
eigenvalues, HBM against NS, the spectra, the time integration's accuracy) recomputed in a subprocess with
numba, OpenBLAS and NumPy told to target a generic CPU of this machine's architecture, then compared with the
committed results by :func:`driveline.regression.compare_dirs` (each column by its kind); and the exact
branch's grazings over a stretch where they are narrow windows, recomputed there from another start for a
generic CPU, against the committed ones."""

import os
import platform
import shutil
import subprocess
import sys

import numpy as np
import pytest
from hang import HANG_S

from driveline import REPO_ROOT
from driveline.regression import compare_dirs
from driveline.studies.registry import chapter

pytestmark = [pytest.mark.processes, pytest.mark.book]

#: chapters cheap enough to recompute here, between them using numba's kernels, BLAS and NumPy's loops
CHAPTERS = ("model", "fig08", "fig11", "ns_accuracy")


def _generic_cpu() -> dict[str, str]:
    """The environment that makes numba, OpenBLAS and NumPy target a generic CPU of this architecture."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    env = {"NUMBA_CPU_NAME": "generic"}
    if platform.machine() in ("x86_64", "AMD64"):
        env["OPENBLAS_CORETYPE"] = "Sandybridge"
    elif platform.machine() in ("aarch64", "arm64"):
        env["OPENBLAS_CORETYPE"] = "ARMV8"
    disable = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
    if disable:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(disable)
    return env


def test_results_recomputed_for_a_generic_cpu_pass_the_regeneration_check(tmp_path):
    out, ref = tmp_path / "results", tmp_path / "reference"
    out.mkdir()
    ref.mkdir()
    env = {**os.environ, **_generic_cpu(), "DRIVELINE_RESULTS_DIR": str(out), "DRIVELINE_CACHE": "1",
           "DRIVELINE_CACHE_DIR": str(tmp_path / "cache"), "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    for name in CHAPTERS:
        p = subprocess.run([sys.executable, "-m", "driveline", "run", name], env=env, cwd=REPO_ROOT,
                           capture_output=True, text=True, timeout=HANG_S)
        assert p.returncode == 0, p.stderr[-2000:]
        for f in (*chapter(name).result_files, f"{name}_settings.json"):
            if (REPO_ROOT / "data" / "results" / f).exists():
                shutil.copy(REPO_ROOT / "data" / "results" / f, ref / f)
    for f in list(out.iterdir()):
        if f.name.endswith("_timing.csv"):
            f.unlink()
    diffs = compare_dirs(out, ref)
    assert not diffs, "\n".join(f"{k}: {v}" for k, v in diffs.items())


#: a stretch of the exact branch where its grazings are narrow windows of an extra contact (24 -> 26 -> 24
#: events, about 2e-4 wide in omega_bar), which a path that stepped over some of them resolved differently
#: on each CPU (65 grazings here against 63 on a generic build) until they were located by bisection
WINDOWS = (0.905, 0.925)

_BRANCH = """
import sys
from driveline import exact
from driveline.paper import Driveline
from driveline.smoothing import ExactBacklash
from driveline.studies._base import paper_params
br = exact.branch(Driveline(paper_params(None), ExactBacklash), (float(sys.argv[1]), float(sys.argv[2])))
assert br.success, br.message
br.grazing.to_csv(sys.argv[3], index=False)
"""


def test_the_exact_branch_finds_the_committed_grazings_on_a_generic_cpu_from_another_start(tmp_path):
    """Over WINDOWS, started at its low end rather than at 0.5 (another path) and computed for a generic CPU,
    the exact branch has the committed branch's grazings there: the same events before and after each, in the
    same order, each within 1e-8 in omega_bar (they are bracketed to exact.GRAZING_TOL = 1e-9)."""
    import pandas as pd

    from driveline import exact

    env = {**os.environ, **_generic_cpu(), "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    out = tmp_path / "grazing.csv"
    p = subprocess.run([sys.executable, "-c", _BRANCH, *map(str, WINDOWS), str(out)], env=env, cwd=REPO_ROOT,
                       capture_output=True, text=True, timeout=HANG_S)
    assert p.returncode == 0, p.stderr[-2000:]
    ours = pd.read_csv(out)
    ref = pd.read_csv(REPO_ROOT / "data" / "results" / "unsmoothed_exact_events.csv")
    ref = ref[(ref["omega_bar"] > WINDOWS[0]) & (ref["omega_bar"] < WINDOWS[1])]
    assert len(ref) >= 6 and (ref["events_before"].max() == 26)      # the windows are in the committed table
    assert len(ours) == len(ref), (ours, ref)
    for col in ("events_before", "events_after"):
        assert ours[col].tolist() == ref[col].tolist()
    assert np.max(np.abs(ours["omega_bar"].to_numpy() - ref["omega_bar"].to_numpy())) < 1e-8
    assert (ours["bracket"] <= 2 * exact.GRAZING_TOL).all()
