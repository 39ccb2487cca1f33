"""Integrity of ``python -m paper_repro``'s outputs: the committed ledger and the output
folders (the library commands' integrity: tests/test_integrity.py)."""

from __future__ import annotations

from pathlib import Path

import pytest


def test_partial_ledger_never_overwrites_the_committed_one(capsys):
    import paper_repro.__main__ as cli
    from paper_repro import FIGURES

    before = (FIGURES / "claims.json").read_bytes()
    with pytest.raises(SystemExit) as exc:
        cli.main(["claims", "--only", "dynamics"])
    assert exc.value.code == 2 and "--json" in capsys.readouterr().err
    assert (FIGURES / "claims.json").read_bytes() == before


@pytest.mark.parametrize("args", [["fig1", "--outdir"], ["site", "--out"]])
def test_paper_repro_output_folders_are_validated(tmp_path, capsys, args):
    import paper_repro.__main__ as cli

    a_file = tmp_path / "f.txt"
    a_file.write_text("x")
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    for bad in (a_file, loop, Path("/proc/lagproof-out")):
        with pytest.raises(SystemExit) as exc:
            cli.main([*args, str(bad)])
        assert exc.value.code == 2, bad
        assert "Traceback" not in capsys.readouterr().err
    assert a_file.read_text() == "x"


def test_paper_repro_outdir_never_overwrites_foreign_files(tmp_path, capsys):
    import paper_repro.__main__ as cli

    (tmp_path / "thesis.tex").write_text("mine")
    with pytest.raises(SystemExit) as exc:
        cli.main(["fig5", "--outdir", str(tmp_path)])
    assert exc.value.code == 2 and "thesis.tex" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis.tex"]


def test_paper_repro_builds_into_a_valid_new_outdir(tmp_path, capsys):
    import paper_repro.__main__ as cli

    assert cli.main(["fig5", "--outdir", str(tmp_path / "new")]) == 0
    names = sorted(p.name for p in (tmp_path / "new").iterdir())
    assert names == [
        "fig5_sgn_comparison.csv",
        "fig5_sgn_comparison.pdf",
        "fig5_sgn_comparison.png",
    ]
    assert "wrote" in capsys.readouterr().out
