"""The regeneration check passes on results computed for another vector width: a few chapters (the model's
eigenvalues, HBM against NS, the spectra, the time integration's accuracy) recomputed in a subprocess with
numba, OpenBLAS and NumPy told to target a generic CPU of this machine's architecture, then compared with the
committed results by :func:`driveline.regression.compare_dirs` (each column by its kind)."""

import os
import platform
import shutil
import subprocess
import sys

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
