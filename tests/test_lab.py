"""`make lab` serves the book's notebooks from the pinned environment."""

import json
import os
import signal
import socket
import subprocess
import time
import urllib.request

import pytest
import yaml
from hang import HANG_S

from driveline import REPO_ROOT

pytestmark = pytest.mark.processes


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_make_lab_serves_every_chapter_notebook(tmp_path):
    port, token = _free_port(), "driveline-test"
    env = dict(os.environ, JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"), JUPYTER_CONFIG_DIR=str(tmp_path / "cfg"),
               JUPYTER_DATA_DIR=str(tmp_path / "data"))
    proc = subprocess.Popen(["make", "-s", "lab", f"LAB_ARGS=--port={port} --ServerApp.token={token}"],
                            cwd=REPO_ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        listing, deadline = None, time.time() + HANG_S
        while time.time() < deadline and proc.poll() is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/contents?token={token}", timeout=HANG_S) as r:
                    listing = json.load(r)
                break
            except OSError:
                time.sleep(0.5)
        assert listing is not None, f"JupyterLab did not answer on port {port} (make lab exited {proc.poll()})"
        served = {item["name"] for item in listing["content"] if item["type"] == "notebook"}
        toc = yaml.safe_load((REPO_ROOT / "book" / "_toc.yml").read_text())
        chapters = {ch["file"] for part in toc["parts"] for ch in part["chapters"]}
        expected = {f"{c}.ipynb" for c in chapters if (REPO_ROOT / "book" / f"{c}.ipynb").exists()}
        assert expected <= served, sorted(expected - served)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/lab?token={token}", timeout=HANG_S) as r:
            assert r.status == 200 and b"JupyterLab" in r.read()
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=HANG_S)
