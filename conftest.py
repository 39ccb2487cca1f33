"""Repository-wide pytest configuration: the notebooks that belong to the slow set.

A notebook cannot be marked cell by cell (later cells use what earlier ones
computed), so a slow notebook is marked ``slow`` as a whole.  Each notebook reruns
a computation of several seconds (plus a kernel start), so today all are in the
slow set; the library code they call is exercised by the fast tests.  ``pytest -m "not slow"``
(the fast loop, see the README) then skips it; the default run executes everything.
This file sits at the repository root so that it applies however pytest is invoked
(``pytest --nbval notebooks`` does not load ``tests/conftest.py``).
"""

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
