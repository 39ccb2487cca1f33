"""Integrity under hostile input: special files as inputs, outputs that alias inputs.

Every command reads its input through :func:`lagproof.numbers.read_input` (regular files
only, size limit on the bytes read) and validates its output path before any work.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from lagproof.numbers import MAX_INPUT_BYTES, NumberLimitError, read_input

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios" / "example1.toml"


@pytest.fixture(scope="module")
def certificate(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cert") / "example1.cert.json"
    run = _run(["certify", str(SCEN), "--out", str(out)])
    assert run.returncode == 0, run.stdout + run.stderr
    return out


def _commands(bad: Path, tmp: Path, cert: Path) -> dict[str, list[str]]:
    return {
        "certify": ["certify", str(bad), "--out", str(tmp / "c.json")],
        "certify --check (certificate)": ["certify", "--check", str(bad), "--scenario", str(SCEN)],
        "certify --check (scenario)": [
            "certify",
            "--check",
            str(cert),
            "--scenario",
            str(bad),
        ],
        "synthesize": ["synthesize", str(bad), "--out", str(tmp / "s.json")],
        "montecarlo": [
            "montecarlo",
            str(bad),
            "--replicas",
            "2",
            "--horizon",
            "1",
            "--out",
            str(tmp / "mc"),
        ],
        "sweep": ["sweep", str(bad), "--out", str(tmp / "sw"), "--no-progress"],
    }


def _run(args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "lagproof", *args],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
        stdin=subprocess.DEVNULL,
    )


def test_read_input_reads_regular_files(tmp_path):
    f = tmp_path / "a.toml"
    f.write_bytes(b"x = 1\n")
    assert read_input(f) == b"x = 1\n"
    with pytest.raises(FileNotFoundError):
        read_input(tmp_path / "missing.toml")
    with pytest.raises(IsADirectoryError):
        read_input(tmp_path)


def test_read_input_refuses_fifos_and_devices_at_once(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    with pytest.raises(NumberLimitError, match="FIFO"):
        read_input(fifo)  # returns at once: opened non-blocking, no writer needed
    with pytest.raises(NumberLimitError, match="character device"):
        read_input("/dev/zero")


def test_read_input_limits_the_bytes_read(tmp_path, monkeypatch):
    import lagproof.numbers as numbers

    monkeypatch.setattr(numbers, "MAX_INPUT_BYTES", 10)
    f = tmp_path / "big.toml"
    f.write_bytes(b"x" * 11)
    with pytest.raises(NumberLimitError, match="more than the limit of 10 bytes"):
        numbers.read_input(f)
    f.write_bytes(b"x" * 10)
    assert numbers.read_input(f) == b"x" * 10
    assert MAX_INPUT_BYTES == 64 * 2**20


@pytest.mark.slow
@pytest.mark.parametrize("special", ["fifo", "/dev/zero"])
def test_every_command_refuses_special_files(tmp_path, special, certificate):
    if special == "fifo":
        bad = tmp_path / "scenario.toml"
        os.mkfifo(bad)
    else:
        bad = Path(special)
    failures = {}
    for name, args in _commands(bad, tmp_path, certificate).items():
        out = _run(args)
        text = out.stdout + out.stderr
        if out.returncode != 2 or "not a regular file" not in text:
            failures[name] = (out.returncode, text[-300:])
    assert failures == {}


# ------------------------------------------------------------------ outputs


def test_output_file_refusals(tmp_path):
    from lagproof.outputs import OutputPathError, output_file

    src = tmp_path / "s.toml"
    src.write_text("x = 1\n")
    assert output_file(tmp_path / "r.json", [src]) == tmp_path / "r.json"
    for bad, why in (
        ("", "empty"),
        (str(tmp_path), "folder"),
        (str(src), "input"),
        (str(tmp_path / "missing" / "r.json"), "does not exist"),
    ):
        with pytest.raises(OutputPathError, match=why):
            output_file(bad, [src])
    link = tmp_path / "alias.toml"
    link.symlink_to(src)
    with pytest.raises(OutputPathError, match="input"):
        output_file(link, [src])
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    with pytest.raises(OutputPathError):
        output_file(loop, [src])


def test_output_dir_refusals(tmp_path):
    from lagproof.outputs import OutputPathError, output_dir

    src = tmp_path / "s.toml"
    src.write_text("x = 1\n")
    owned = ("replicas.parquet", "summary.json")
    new = tmp_path / "new" / "deeper"
    assert output_dir(new, [src], owned) == new and not new.exists()  # created when written
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "summary.json").write_text("{}")
    (mine / ".replicas.parquet.tmp").write_text("")
    assert output_dir(mine, [src], owned) == mine  # an earlier run's folder
    (mine / "thesis.tex").write_text("mine")
    for bad, why in (
        ("", "empty"),
        ("/", "root"),
        (str(mine), "did not write"),
        (str(src), "not a folder"),
        (str(tmp_path), "did not write"),
        ("/proc/lagproof-out", "cannot write"),
    ):
        with pytest.raises(OutputPathError, match=why):
            output_dir(bad, [src], owned)
    with pytest.raises(OutputPathError, match="overwrite the input"):
        output_dir(tmp_path / "d", [tmp_path / "d" / "summary.json"], owned)


@pytest.mark.slow
def test_commands_refuse_bad_outputs_before_work(tmp_path):
    """Exit 2 at once, nothing written, the input intact (synthesize S --out S, '', '/')."""
    scen = tmp_path / "s.toml"
    scen.write_bytes(SCEN.read_bytes())
    before = scen.read_bytes()
    runs = {
        "synthesize --out S": ["synthesize", str(scen), "--out", str(scen)],
        "synthesize --out ''": ["synthesize", str(scen), "--out", ""],
        "montecarlo --out ''": [
            "montecarlo",
            str(scen),
            "--replicas",
            "1",
            "--horizon",
            "1",
            "--out",
            "",
        ],
        "montecarlo --out /": [
            "montecarlo",
            str(scen),
            "--replicas",
            "1",
            "--horizon",
            "1",
            "--out",
            "/",
        ],
        "montecarlo --out FILE": [
            "montecarlo",
            str(scen),
            "--replicas",
            "1",
            "--horizon",
            "1",
            "--out",
            str(scen),
        ],
        "sweep --out /": ["sweep", str(scen), "--out", "/"],
        "sweep --out ''": ["sweep", str(scen), "--out", ""],
    }
    failures = {}
    for name, args in runs.items():
        out = _run(args)
        if out.returncode != 2 or "Traceback" in out.stderr:
            failures[name] = (out.returncode, (out.stdout + out.stderr)[-300:])
    assert failures == {}
    assert scen.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


@pytest.mark.slow  # a synthesis and two checks (~1.6 s alone, over 2 s under load)
def test_a_synthesis_result_is_re_verified_margin_included(tmp_path, capsys):
    import json

    from lagproof.__main__ import main

    res = tmp_path / "r.json"
    args = ["synthesize", str(SCEN), "--family", "scalar", "--starts", "1", "--out", str(res)]
    assert main([*args, "--no-sampled-check"]) == 0
    capsys.readouterr()
    assert main(["certify", "--check", str(res), "--scenario", str(SCEN)]) == 0
    assert "is the proven joint margin" in capsys.readouterr().out
    d = json.loads(res.read_text())
    d["best"]["certified_margin"] = "1/10"  # an edited claim
    res.write_text(json.dumps(d))
    assert main(["certify", "--check", str(res), "--scenario", str(SCEN)]) == 1
    assert "was edited" in capsys.readouterr().out
    d = json.loads(res.read_text())
    d["best"]["gains"]["K1"][0][0] = "1/3"  # gains that the certificate does not certify
    res.write_text(json.dumps(d))
    assert main(["certify", "--check", str(res), "--scenario", str(SCEN)]) == 1


# ------------------------------------------------------------------ one gate


_H_EPS = (
    "edges = [[0, 1], [0, 2], [4, 2], [2, 3], [1, 4], [3, 4]]",
    "H = [[1, 1e-13, 0, 0], [0, 2, 0, -1], [0, -1, 1, 0], [-1, 0, -1, 2]]",
)
_PIN_01 = (
    "edges = [[0, 1], [0, 2], [4, 2], [2, 3], [1, 4], [3, 4]]",
    'edges = [[4, 2], [2, 3], [1, 4], [3, 4]]\npinned = { "1" = 1, "01" = 2, "2" = 1 }',
)


def _hostile(tmp_path: Path, name: str, edit: tuple[str, str]) -> Path:
    text = SCEN.read_text()
    assert edit[0] in text
    p = tmp_path / f"{name}.toml"
    p.write_text(text.replace(edit[0], edit[1], 1))
    return p


@pytest.mark.slow
@pytest.mark.parametrize(("name", "edit"), [("h-eps", _H_EPS), ("pin-01", _PIN_01)])
def test_every_reader_refuses_what_certify_refuses(tmp_path, name, edit):
    """The certify fuzz suite's hostile graphs, through every command and a sweep base."""
    bad = _hostile(tmp_path, name, edit)
    spec = tmp_path / "spec.toml"
    spec.write_text(
        f'name = "t"\nbase = "{bad.as_posix()}"\n[grid]\ntask = ["certify"]\ngraph = ["base"]\n'
    )
    runs = {
        "certify": ["certify", str(bad), "--out", str(tmp_path / "c.json")],
        "synthesize": ["synthesize", str(bad), "--out", str(tmp_path / "s.json")],
        "montecarlo": [
            "montecarlo",
            str(bad),
            "--replicas",
            "1",
            "--horizon",
            "1",
            "--out",
            str(tmp_path / "mc"),
        ],
        "sweep (base)": ["sweep", str(spec), "--out", str(tmp_path / "sw"), "--no-progress"],
    }
    failures = {}
    for cmd, args in runs.items():
        out = _run(args)
        if out.returncode != 2:
            failures[cmd] = (out.returncode, (out.stdout + out.stderr)[-300:])
    assert failures == {}


def test_certify_validates_the_simulation_sections(tmp_path, capsys):
    from lagproof.__main__ import main

    text = SCEN.read_text()
    i = text.index("x0 = [")
    j = text.index("]", i)
    bad = tmp_path / "x0.toml"
    bad.write_text(text[:i] + "x0 = [0.1, 0.2]" + text[j + 1 :])
    assert main(["certify", str(bad), "--out", str(tmp_path / "c.json")]) == 2
    assert "x0" in capsys.readouterr().err


def test_owned_names_that_are_links_are_refused(tmp_path):
    from lagproof.outputs import OutputPathError, output_dir

    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "part-00001-1.parquet").write_text("precious")
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "parts").symlink_to(victim)
    with pytest.raises(OutputPathError, match="symbolic link"):
        output_dir(out, [], ("results.parquet", "parts", "sweep.json"))
    assert (victim / "part-00001-1.parquet").read_text() == "precious"


# ------------------------------------------------------------------ the audit's attacks


def test_planted_temporary_links_are_refused_and_the_victim_is_untouched(tmp_path):
    from lagproof.outputs import OutputPathError, output_dir

    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    for owned, tmp_name in (
        (("results.parquet", "parts/", "sweep.json"), ".results.parquet.tmp"),
        (("replicas.parquet", "summary.json"), ".replicas.parquet.tmp"),
    ):
        out = tmp_path / f"o{len(tmp_name)}"
        out.mkdir()
        (out / tmp_name).symlink_to(victim)
        with pytest.raises(OutputPathError, match="symbolic link"):
            output_dir(out, [], owned)
    assert victim.read_text() == "precious"


@pytest.mark.parametrize(
    ("plant", "message"),
    [
        (lambda o: (o / "parts").write_text(""), "is not a folder"),
        (lambda o: (o / "sweep.json").mkdir(), "is not a file"),
        (lambda o: (o / "results.parquet").mkdir(), "is not a file"),
        (lambda o: ((o / "parts").mkdir(), (o / "parts" / "notes.txt").write_text("x")), "notes"),
    ],
)
def test_owned_names_of_the_wrong_kind_are_exit_2_before_any_work(tmp_path, capsys, plant, message):
    from lagproof.__main__ import main

    spec = tmp_path / "spec.toml"
    spec.write_text(
        f'name = "t"\nbase = "{SCEN.as_posix()}"\n[grid]\ntask = ["certify"]\ngraph = ["chain"]\n'
        "N = [3]\n"
    )
    out = tmp_path / "o"
    out.mkdir()
    plant(out)
    before = sorted(p.name for p in out.iterdir())
    assert main(["sweep", str(spec), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr()
    assert message in err.out + err.err and "Traceback" not in err.err
    assert sorted(p.name for p in out.iterdir()) == before  # nothing written (no sweep.json)


def test_a_synthesis_result_with_contradicting_claims_fails_the_check(tmp_path, capsys):
    import json

    from lagproof.__main__ import main

    res = tmp_path / "r.json"
    args = ["synthesize", str(SCEN), "--family", "scalar", "--starts", "1", "--out", str(res)]
    assert main([*args, "--no-sampled-check"]) == 0
    good = json.loads(res.read_text())
    for edit in (
        lambda d: d.update(proven=False),
        lambda d: d["best"].update(certified_margin_float=0.9),
        lambda d: d.update(scenario="someone-else"),
        lambda d: d["best"].update(ratio_to_reference=51.5),
    ):
        d = json.loads(json.dumps(good))
        edit(d)
        res.write_text(json.dumps(d))
        capsys.readouterr()
        assert main(["certify", "--check", str(res), "--scenario", str(SCEN)]) == 1
        assert "inconsistent" in capsys.readouterr().out
