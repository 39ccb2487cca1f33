"""The public API: every name in ``lagproof.__all__`` exists and is documented."""

import lagproof


def test_all_names_exist_and_have_docstrings():
    for name in lagproof.__all__:
        obj = getattr(lagproof, name)
        if name != "__version__":
            assert obj.__doc__, f"lagproof.{name} has no docstring"


def test_all_is_unique():
    assert len(set(lagproof.__all__)) == len(lagproof.__all__)
