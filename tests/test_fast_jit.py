import os
import subprocess
import sys

import pytest

from rlcourse import fast


@pytest.mark.slow
@pytest.mark.skipif(not fast.available(), reason="numba is not installed")
def test_training_works_where_no_cache_folder_is_writable():
    # ZipCacheLocator only serves code inside zip files: numba then finds no
    # place to cache anything, as in a read-only install with a read-only home.
    # CliffWalking's kernels: quicker to compile than CartPole's.
    code = (
        "import dataclasses, rlcourse\n"
        "env_id = 'CliffWalking-v1'\n"
        "cfg = dataclasses.replace(rlcourse.config_for(env_id), episodes=5)\n"
        "print(rlcourse.train(env_id, cfg).engine)\n"
    )
    env = {**os.environ, "NUMBA_CACHE_LOCATOR_CLASSES": "ZipCacheLocator"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    *notices, engine = out.stdout.strip().splitlines()
    assert engine == "fast"
    # numba 0.68 then has no cache (it compiles in every process, and the
    # notice says so: tests/test_progress.py); numba 0.60 still caches here.
    assert all(n.startswith("Compiling the fast engine for") for n in notices)
