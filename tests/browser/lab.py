"""A JupyterLab server for the browser tests: the notebooks, on 127.0.0.1.

``tests/browser/conftest.py``'s ``jupyterlab`` fixture starts one for the
whole session (the JupyterLab run of every notebook, its axe scan on the same
page, and the accessibility notebook all use it) and always stops it.

JupyterLab is started from this interpreter's environment (``sys.executable
-m jupyter lab``) on 127.0.0.1, on a free port, without a token, with its
settings, runtime and workspace folders in a temporary directory and the
notebooks copied there, so that nothing it saves can touch the repository.
With ``RLCOURSE_BROWSER_STUDENT=1`` it serves the *student copies*
(``rlcourse.teaching.student``) instead of the notebooks. ``RLCOURSE_BROWSER_NOTEBOOKS``
names another folder of notebooks, for development.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOK_DIR = Path(os.environ.get("RLCOURSE_BROWSER_NOTEBOOKS", ROOT / "notebooks"))
STUDENT = os.environ.get("RLCOURSE_BROWSER_STUDENT") == "1"

# JupyterLab settings for a clean, deterministic page.
LAB_SETTINGS = {
    # Attach every cell to the DOM, so that off-screen outputs can be checked.
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {
        "windowingMode": "none"
    },
    # No news or update pop-ups covering the page.
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {
        "fetchNews": "false",
        "checkForUpdates": False,
    },
    # Never write executed outputs back to disk (but for an explicit save).
    "@jupyterlab/docmanager-extension/plugin.jupyterlab-settings": {"autosave": False},
    # A save keeps the widgets' state: the site builds from such copies.
    "@jupyter-widgets/jupyterlab-manager/plugin.jupyterlab-settings": {
        "saveState": True
    },
}
#: Each running server's folder (settings, runtime, root), by URL.
FOLDERS: dict[str, Path] = {}


def notebooks() -> list[Path]:
    """The notebooks the server holds (as student copies with STUDENT)."""
    return sorted(NOTEBOOK_DIR.glob("*.ipynb"))


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextlib.contextmanager
def serve(tmp: Path) -> Iterator[str]:
    """A JupyterLab server on a free port, always stopped; yields its URL.

    The notebooks are under ``notebooks/`` of its root, ``tmp / "root"``.
    """
    settings = tmp / "settings"
    for name, values in LAB_SETTINGS.items():
        path = settings / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values))
    served = tmp / "root"
    if STUDENT:
        from rlcourse.teaching.student import write_student_copies

        write_student_copies(NOTEBOOK_DIR, served / "notebooks")
    else:
        shutil.copytree(NOTEBOOK_DIR, served / "notebooks")
    port = _free_port()
    env = {
        **os.environ,
        "JUPYTER_RUNTIME_DIR": str(tmp / "runtime"),
        "JUPYTER_CONFIG_DIR": str(tmp / "config"),
        "JUPYTERLAB_SETTINGS_DIR": str(settings),
        "JUPYTERLAB_WORKSPACES_DIR": str(tmp / "workspaces"),
        "SDL_VIDEODRIVER": "dummy",
    }
    command = [
        sys.executable,
        "-m",
        "jupyter",
        "lab",
        "--no-browser",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        "--IdentityProvider.token=",
        "--ServerApp.password=",
        "--ServerApp.allow_root=True",
        f"--ServerApp.root_dir={served}",
        f"--LabApp.user_settings_dir={settings}",
        f"--LabApp.workspaces_dir={tmp / 'workspaces'}",
    ]
    log_path = tmp / "jupyterlab.log"
    url = f"http://127.0.0.1:{port}"
    FOLDERS[url] = tmp
    with open(log_path, "w") as log:
        server = subprocess.Popen(
            command,
            cwd=served,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            deadline = time.monotonic() + 90
            while True:
                if server.poll() is not None:
                    pytest.fail(
                        f"JupyterLab exited with {server.returncode}:\n"
                        + log_path.read_text()[-3000:]
                    )
                try:
                    with urllib.request.urlopen(f"{url}/api/status", timeout=5):
                        break
                except OSError:
                    if time.monotonic() > deadline:
                        pytest.fail(
                            "JupyterLab did not answer within 90 s:\n"
                            + log_path.read_text()[-3000:]
                        )
                    time.sleep(0.5)
            yield url
        finally:
            _stop(server)


def _stop(server: subprocess.Popen) -> None:
    """Stop the server and everything it started (kernels), whatever happens."""
    if server.poll() is None:
        server.send_signal(signal.SIGTERM)  # graceful: shuts its kernels down
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(server.pid, signal.SIGKILL)  # anything left in its group
    except (ProcessLookupError, PermissionError):
        pass
    if server.poll() is None:
        server.kill()
        server.wait(timeout=10)


def shut_down_kernels(page, url: str) -> None:
    """Shut every kernel down through the server's API (frees the CPU)."""
    try:
        page.evaluate(
            """async () => {
                const xsrf = (document.cookie.match(/_xsrf=([^;]+)/) || [])[1] || '';
                const headers = {'X-XSRFToken': decodeURIComponent(xsrf)};
                const sessions = await (await fetch('/api/sessions')).json();
                for (const s of sessions) {
                    await fetch('/api/sessions/' + s.id, {method: 'DELETE', headers});
                }
            }"""
        )
    except Exception:
        pass  # the server is stopped at the end anyway
