"""numba's on-disk cache keyed on the package's code (coopmanip.codehash), in a fresh process."""

import os
import subprocess
import sys

from coopmanip.codehash import source_hash


def _env(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    return env


def test_importing_coopmanip_keys_numba_cache_on_the_code(tmp_path):
    code = "import coopmanip, numba.core.config as c; print(c.CACHE_DIR)"
    out = subprocess.run([sys.executable, "-c", code], env=_env(tmp_path), capture_output=True,
                         text=True, check=True).stdout.strip()  # fmt: skip
    assert out == str(tmp_path / "coopmanip" / "numba" / source_hash())


def test_a_cache_dir_given_or_numba_imported_first_is_left_alone(tmp_path):
    env = {**_env(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "mine")}
    code = "import coopmanip, os; print(os.environ['NUMBA_CACHE_DIR'])"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.strip()  # fmt: skip
    assert out == str(tmp_path / "mine")
    code = "import numba, coopmanip, os; print(os.environ.get('NUMBA_CACHE_DIR'))"
    out = subprocess.run([sys.executable, "-c", code], env=_env(tmp_path), capture_output=True,
                         text=True, check=True).stdout.strip()  # fmt: skip
    assert out == "None"


def test_the_hash_is_the_run_keys_code_part():
    from coopmanip.experiments.resume import code_version
    from coopmanip.provenance import versions_hash

    assert code_version() == f"{source_hash()}-{versions_hash()}" and len(source_hash()) == 16
