"""Repository-wide pytest configuration: the notebooks that belong to the slow set.

A notebook cannot be marked cell by cell (later cells use what earlier ones
computed), so a slow notebook is marked ``slow`` as a whole.  Each notebook reruns
a computation of several seconds (plus a kernel start), so today all are in the
slow set; the library code they call is exercised by the fast tests.  ``pytest -m "not slow"``
(the fast loop, see the README) then skips it; the default run executes everything.
This file sits at the repository root so that it applies however pytest is invoked
(``pytest --nbval notebooks`` does not load ``tests/conftest.py``).
"""

import os
import sys

# Under pytest-xdist (the README's ``-n 2``) each worker gets one OpenBLAS thread: two workers
# with two spinning BLAS threads each on two cores slowed the suite by half.  Set before
# numpy is imported (OpenBLAS reads it when it loads); explicit settings are kept.
if os.environ.get("PYTEST_XDIST_WORKER") and "numpy" not in sys.modules:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest

#: Notebooks marked ``slow`` (paths relative to the repository root), with why.
SLOW_NOTEBOOKS = {
    "notebooks/01_dynamics_and_properties.ipynb": "derives the dynamics for n = 1..3 (~10 s)",
    "notebooks/02_lmi_feasibility.ipynb": "solves and certifies the LMIs (~10 s)",
    "notebooks/03_theorem1_proof.ipynb": "decides every proof step of Theorem 1 (~10 s)",
    "notebooks/04_theorem2_proof.ipynb": "decides every proof step of Theorem 2 (~10 s)",
    "notebooks/05_example1_simulation.ipynb": "reruns Example 1's simulations (~40 s)",
    "notebooks/06_example2_simulation.ipynb": "reruns Example 2's simulations (~15 s)",
    "notebooks/07_gain_synthesis.ipynb": "synthesises and certifies gains, simulates them (~10 s)",
    "notebooks/08_robustness.ipynb": "loads or reruns the Monte Carlo replicas (~10 s)",
}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Add the ``slow`` marker to every cell of the notebooks in :data:`SLOW_NOTEBOOKS`.

    Parameters
    ----------
    config : pytest.Config
        The session's configuration (for the repository root).
    items : list of pytest.Item
        The collected items; modified in place.
    """
    for item in items:
        try:
            rel = item.path.resolve().relative_to(config.rootpath.resolve()).as_posix()
        except ValueError:  # outside the repository
            continue
        if rel in SLOW_NOTEBOOKS:
            item.add_marker(pytest.mark.slow)


# ------------------------------------------------------------------ the fast loop's budget
#: The fast loop (``pytest -m "not slow"``) must take under a minute on a 2-core machine; a
#: test outside ``slow`` may take at most this many seconds (its call; a module fixture's
#: set-up is shared by the module's tests), else it fails, naming its time: mark it
#: ``slow`` or make it cheaper.  Enforced when the
#: marker expression is ``not slow`` (in the full run the two xdist workers and the
#: concurrent subprocess tests load both cores, so times there are not a test's own).
FAST_TEST_BUDGET_S = 2.0
#: The whole fast loop's budget (s), stated for the README and benchmarks/fast_loop.py.
FAST_LOOP_BUDGET_S = 60.0


def _fast_loop(config: pytest.Config) -> bool:
    return (config.getoption("markexpr", "") or "").strip() == "not slow"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    outcome = yield
    report = outcome.get_result()
    total = call.duration
    if (
        report.when == "call"
        and _fast_loop(item.config)
        and item.get_closest_marker("slow") is None
        and total > FAST_TEST_BUDGET_S
        and report.passed
    ):
        report.outcome = "failed"
        report.longrepr = (
            f"{item.nodeid} took {total:.2f} s, over the fast loop's per-test budget of "
            f"{FAST_TEST_BUDGET_S} s (conftest.FAST_TEST_BUDGET_S): mark it @pytest.mark.slow "
            "or make it cheaper"
        )


def pytest_sessionstart(session: pytest.Session) -> None:
    """Compile lagproof's kernels before any test is timed (numba caches them on disk).

    On a fresh clone the first compilation takes a few seconds, once; without this it
    would be charged to whichever fast test first simulates.
    """
    from lagproof.warmup import warm_up

    warm_up()
