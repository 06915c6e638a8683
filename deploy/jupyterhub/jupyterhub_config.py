"""JupyterHub on one machine for a class taking the rlcourse notebooks.

Run from the environment that holds the course (see README, "JupyterHub")::

    jupyterhub -f deploy/jupyterhub/jupyterhub_config.py

What it sets, and nothing else (JupyterHub's defaults do the rest: the
system's users log in through PAM, each gets a server started as that user):

* the course's environment: every student's server is this environment's
  ``jupyterhub-singleuser`` (the one holding ``rlcourse``, JupyterLab and the
  widget front end), opening JupyterLab;
* the student copies in each home: before a server starts, the copies in
  ``RLCOURSE_STUDENT_COPIES`` (default ``/srv/rlcourse/student``, written by
  ``python -m rlcourse.student notebooks /srv/rlcourse/student``) are copied
  into ``~/rlcourse/``, file by file, never over a file that is already there
  (a student's work is never replaced; a notebook added later appears at the
  next start);
* idle servers culled by the ``jupyterhub-idle-culler`` service (after
  ``RLCOURSE_CULL_TIMEOUT`` seconds without activity, default 3600).

The proxy is configurable-http-proxy, found on ``PATH`` or in
``deploy/jupyterhub/node_modules`` (``npm ci --prefix deploy/jupyterhub``).
tests/test_hub.py loads this file and overrides only what a test needs
(loopback ports, a temporary database, ``DummyAuthenticator``).
"""

import os
import pwd
import shutil
import sys
from pathlib import Path

c = get_config()  # noqa: F821 - JupyterHub's config loader defines it

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent  # this environment's scripts
STUDENT_COPIES = Path(
    os.environ.get("RLCOURSE_STUDENT_COPIES", "/srv/rlcourse/student")
)
COURSE_FOLDER = "rlcourse"  # in each home
CULL_TIMEOUT_S = int(os.environ.get("RLCOURSE_CULL_TIMEOUT", "3600"))


def home_of(spawner) -> Path:
    """The home a student's server starts in (the spawner's, else the system's)."""
    template = getattr(spawner, "home_dir_template", None)
    if template:  # SimpleLocalProcessSpawner
        return Path(template.format(username=spawner.user.name))
    return Path(pwd.getpwnam(spawner.user.name).pw_dir)


def give_student_copies(spawner) -> None:
    """Copy the student copies missing from ``~/rlcourse`` (never overwrites)."""
    if not STUDENT_COPIES.is_dir():
        raise RuntimeError(
            f"RLCOURSE_STUDENT_COPIES={STUDENT_COPIES} is not a folder: write the "
            f"copies there with `python -m rlcourse.student notebooks {STUDENT_COPIES}`"
        )
    home = home_of(spawner)
    target = home / COURSE_FOLDER
    owner = None
    if os.geteuid() == 0 and not getattr(spawner, "home_dir_template", None):
        entry = pwd.getpwnam(spawner.user.name)
        owner = (entry.pw_uid, entry.pw_gid)
    for source in sorted(STUDENT_COPIES.rglob("*")):
        if not source.is_file() or ".ipynb_checkpoints" in source.parts:
            continue
        copy = target / source.relative_to(STUDENT_COPIES)
        if copy.exists():
            continue
        copy.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, copy)
        if owner is not None:  # the hub runs as root: the student owns the copy
            for path in [copy, *copy.relative_to(home).parents]:
                os.chown(home / path, *owner)


c.Spawner.cmd = [str(BIN / "jupyterhub-singleuser")]
c.Spawner.default_url = "/lab"
c.Spawner.pre_spawn_hook = give_student_copies
# Gymnasium's renderer (pygame) has no display on a server.
c.Spawner.environment = {"SDL_VIDEODRIVER": "dummy"}
# The first start compiles the numba engine (a few seconds) on a busy node.
c.Spawner.start_timeout = 120
c.Spawner.http_timeout = 120

chp = shutil.which("configurable-http-proxy") or str(
    HERE / "node_modules" / ".bin" / "configurable-http-proxy"
)
c.ConfigurableHTTPProxy.command = [chp]

# Idle culling, as jupyterhub-idle-culler's README sets it up: a hub-managed
# service with just the scopes it needs.
c.JupyterHub.services = [
    {
        "name": "idle-culler",
        "command": [
            sys.executable,
            "-m",
            "jupyterhub_idle_culler",
            f"--timeout={CULL_TIMEOUT_S}",
            f"--cull-every={max(CULL_TIMEOUT_S // 6, 10)}",
        ],
    }
]
c.JupyterHub.load_roles = [
    {
        "name": "idle-culler",
        "scopes": [
            "list:users",
            "read:users:activity",
            "read:servers",
            "delete:servers",
        ],
        "services": ["idle-culler"],
    }
]
