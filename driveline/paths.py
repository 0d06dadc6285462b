"""Where the repository's data lives (the package is installed editable)."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
DATA_DIR = REPO_ROOT / "data"


def paper_data_path(name: str) -> Path:
    """Path of a file under ``data/paper/``; raises if the checkout lacks it.

    Parameters
    ----------
    name : str
        The file's name under ``data/paper/``.

    Returns
    -------
    Path
        Path of a file under ``data/paper/``; raises if the checkout lacks it.
    """
    path = DATA_DIR / "paper" / name
    if not path.exists():
        raise FileNotFoundError(
            f"{path} not found: driveline reads the paper's data from the repository; "
            "install it editable (pip install -e .) from a full checkout"
        )
    return path


def results_dir() -> Path:
    """Folder the studies write to: ``data/results/``, or ``$DRIVELINE_RESULTS_DIR`` if set.

    The test suite sets the variable so that regenerated results land in a
    temporary folder and can be compared with the committed ones.

    Returns
    -------
    Path
        Folder the studies write to: ``data/results/``, or ``$DRIVELINE_RESULTS_DIR`` if set.
    """
    env = os.environ.get("DRIVELINE_RESULTS_DIR")
    return Path(env) if env else DATA_DIR / "results"


def results_path(name: str) -> Path:
    """Path of ``<results_dir()>/<name>`` (the folder is created if missing).

    Parameters
    ----------
    name : str
        The file's name.

    Returns
    -------
    Path
        Path of ``<results_dir()>/<name>`` (the folder is created if missing).
    """
    folder = results_dir()
    folder.mkdir(parents=True, exist_ok=True)
    return folder / name
