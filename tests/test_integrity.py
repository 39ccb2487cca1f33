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
from paper_repro import ROOT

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
