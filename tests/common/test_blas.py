"""One BLAS thread by default, whichever of numpy and the testbed is imported first."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from common.blas import BLAS_ENV_VARS

ROOT = Path(__file__).resolve().parents[2]
COUNT = ("import json; from threadpoolctl import threadpool_info; "
         "print(json.dumps([i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas']))")


def _blas_threads(code: str, **env) -> list[int]:
    clean = {k: v for k, v in os.environ.items() if k not in BLAS_ENV_VARS}
    out = subprocess.run([sys.executable, "-c", code + "; " + COUNT], cwd=ROOT, env={**clean, **env},
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def cores():
    counts = _blas_threads("import numpy")
    if not counts:
        pytest.skip("no BLAS library reported by threadpoolctl")
    if max(counts) < 2:
        pytest.skip("BLAS starts with one thread here: nothing to limit")
    return max(counts)


@pytest.mark.parametrize("code", ["import learners; import numpy", "import numpy; import learners",
                                  "import numpy, scipy.linalg; import scenarios", "import numpy; import sim"])
def test_one_blas_thread_whatever_was_imported_first(cores, code):
    assert _blas_threads(code) == [1] * len(_blas_threads(code))


def test_a_thread_count_the_user_set_is_kept(cores):
    assert set(_blas_threads("import numpy; import learners", OMP_NUM_THREADS="2")) == {2}
    assert set(_blas_threads("import learners; import numpy", OMP_NUM_THREADS="2")) == {2}
