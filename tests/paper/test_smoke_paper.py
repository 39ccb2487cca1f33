"""Smoke tests of the paper package for the fast loop (``pytest -m "not slow"``): every
paper_repro module is imported and every figure script runs end to end, on short simulations
instead of the paper's horizons (lagproof's modules: tests/test_smoke.py).

The figure scripts' real runs are exercised by ``python -m paper_repro check`` (in CI).
"""

import importlib
import pkgutil

import numpy as np
import pytest

import lagproof
import paper_repro
from paper_repro.figures import figure_modules


def _all_modules() -> list[str]:
    names = []
    for pkg in (lagproof, paper_repro):
        names.append(pkg.__name__)
        names += [m.name for m in pkgutil.walk_packages(pkg.__path__, prefix=f"{pkg.__name__}.")]
    return sorted(names)


#: Every module of both packages (the walk the test below checks).
MODULES = _all_modules()
#: The paper_repro modules (lagproof's are imported by tests/test_smoke.py).
PAPER_MODULES = [m for m in MODULES if m.partition(".")[0] == "paper_repro"]


def test_module_walk_sees_the_known_modules():
    for name in (
        "lagproof.dynamics",
        "lagproof.proofs.theorem1",
        "paper_repro.checks.dynamics",
        "paper_repro.figures.fig8_ex2_phase",
        "paper_repro.__main__",
    ):
        assert name in MODULES


@pytest.mark.parametrize("name", PAPER_MODULES)
def test_every_module_imports(name):
    mod = importlib.import_module(name)
    assert mod.__doc__, f"{name} has no module docstring"
    for public in getattr(mod, "__all__", ()):
        assert hasattr(mod, public), f"{name}.__all__ names {public!r}, which does not exist"


# --------------------------------------------------------------------------- figures

#: Horizon (s) of the stand-in runs: long enough for every plotted window below.
TINY_HORIZON = 3.0


@pytest.fixture(scope="module")
def tiny_runs():
    """Stand-ins for the simulation runners the figure scripts call (short horizons)."""
    from paper_repro import examples

    ex1 = examples.run_example1_batch(horizon=1.0)
    ex2 = examples.run_example2(horizon=TINY_HORIZON)
    return {
        "run_example1_batch": lambda: ex1,
        "run_example2": lambda: ex2,
        # Fig. 8's windows scaled into the short run (the real ones start at 2.25 s, end at 80 s)
        "FIG8_WINDOWS": {"full": (0.5, TINY_HORIZON), "late": (2.0, TINY_HORIZON)},
    }


#: Figures that run reduced synthesis / Monte Carlo jobs (~15 s) or the Examples' runs (2-3 s)
#: over the fast loop's 2 s budget: slow.
SLOW_FIGURES = {"fig2", "fig3", "fig4", "fig6", "fig7", "fig8", "fig9", "fig10"}


@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_FIGURES else n for n in figure_modules()],
)
def test_figure_script_smoke(name, tiny_runs, tmp_path, monkeypatch):
    mod = figure_modules()[name]
    runners = {k for k in vars(mod) if k.startswith("run_")}
    assert runners <= set(tiny_runs), f"{name} calls {runners - set(tiny_runs)}: add a stand-in"
    for attr, value in tiny_runs.items():
        if hasattr(mod, attr):
            monkeypatch.setattr(mod, attr, value)
    out = tmp_path / "deep" / "folder"  # any folder, created on demand
    paths = mod.make(out)
    assert sorted(p.name for p in paths) == sorted(p.name for p in out.iterdir())
    suffixes = {p.suffix for p in paths}
    assert {".png", ".pdf"} <= suffixes and suffixes & {".csv", ".npz"}, suffixes
    for p in paths:
        assert p.name.startswith(name + "_"), p.name
        data = p.read_bytes()
        if p.suffix == ".png":
            assert data.startswith(b"\x89PNG")
        elif p.suffix == ".pdf":
            assert data.startswith(b"%PDF")
        elif p.suffix == ".csv":
            lines = data.decode().splitlines()
            widths = {len(line.split(",")) for line in lines[1:]}
            assert len(lines) > 1 and len(widths) == 1, p.name
            if not p.name.endswith("_H.csv"):  # H.csv is a bare matrix, the others have a header
                assert widths == {len(lines[0].split(","))}, p.name
                # numeric columns hold numbers (label columns, e.g. a law variant, are allowed;
                # inf is data: a settling time that never came)
                rows = [line.split(",") for line in lines[1:]]
                for col in zip(*rows, strict=True):
                    try:
                        values = np.array([float(v) for v in col])
                    except ValueError:
                        continue
                    assert not np.isnan(values).any(), p.name
