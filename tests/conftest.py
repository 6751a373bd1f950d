"""Shared fixtures: equilibria are cheap (about a millisecond) once a structure is built."""

import os

# one BLAS thread per process, set before any worker starts (they inherit it): the workers already use every core,
# and 2 workers with 2 OpenBLAS threads each took 58 s for the two longest study tests against 45 s with one
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import pytest  # noqa: E402

from arecibo_casadi import original, solve_equilibrium  # noqa: E402


@pytest.fixture(scope="session")
def eq_original():
    return solve_equilibrium(original())


@pytest.fixture(autouse=True, scope="session")
def _system_temp_folder(tmp_path_factory):
    """The system's temporary folder of this test session, so that what the code puts there (the results of a
    run whose own folder failed: arecibo-simulate-*) goes with the session's tmp_path, not into /tmp for good."""
    import os
    import tempfile

    folder = tmp_path_factory.mktemp("system-tmp")
    saved_env, saved_dir = os.environ.get("TMPDIR"), tempfile.tempdir
    os.environ["TMPDIR"] = str(folder)
    tempfile.tempdir = str(folder)
    yield folder
    tempfile.tempdir = saved_dir
    if saved_env is None:
        os.environ.pop("TMPDIR", None)
    else:
        os.environ["TMPDIR"] = saved_env


#: the test files whose tests run longest (each study end to end, seconds to a minute): run first, so that the
#: workers share them at the start instead of one worker finishing them alone at the end
LONG_FIRST = ("test_studies.py",)


def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda item: item.path.name not in LONG_FIRST)  # stable: the order within each group is kept
