"""Tests for lagproof.sweep.probe_scheduler: a --scheduler that is not a Dask scheduler is
refused (exit 2) within a bounded time, never waited on."""

from __future__ import annotations

import http.server
import socket
import threading
import time
from pathlib import Path

import pytest

from lagproof.sweep import SchedulerError, probe_scheduler

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("address", ["foo", "tcp://", "tcp://host", "tcp://h:0", "tcp://h:99999",
                                     "http://127.0.0.1:8786", ""])  # fmt: skip
def test_a_malformed_address_is_refused_at_once(address):
    with pytest.raises(SchedulerError, match="is not tcp://HOST:PORT"):
        probe_scheduler(address)


def test_a_closed_port_is_refused_at_once():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    t0 = time.perf_counter()
    with pytest.raises(SchedulerError, match="nothing answers"):
        probe_scheduler(f"tcp://127.0.0.1:{port}")
    assert time.perf_counter() - t0 < 5


def test_a_silent_listener_is_refused_after_the_timeout():
    ls = socket.socket()
    ls.bind(("127.0.0.1", 0))
    ls.listen(5)
    try:
        t0 = time.perf_counter()
        with pytest.raises(SchedulerError, match="is not a Dask scheduler"):
            probe_scheduler(f"tcp://127.0.0.1:{ls.getsockname()[1]}", timeout=0.5)
        assert time.perf_counter() - t0 < 5
    finally:
        ls.close()


def test_an_http_server_is_not_a_scheduler():
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *a):  # no request log on stderr
            pass

    srv = http.server.HTTPServer(("127.0.0.1", 0), Quiet)
    th = threading.Thread(target=srv.serve_forever, daemon=True)
    th.start()
    try:
        with pytest.raises(SchedulerError, match="is not a Dask scheduler"):
            probe_scheduler(f"tcp://127.0.0.1:{srv.server_port}", timeout=0.5)
    finally:
        srv.shutdown()
        srv.server_close()


@pytest.mark.slow
def test_a_real_scheduler_passes_and_the_cli_refuses_a_fake_with_exit_2(tmp_path, capsys):
    from distributed import LocalCluster

    from lagproof.__main__ import main

    with LocalCluster(n_workers=0, processes=False, protocol="tcp://", host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as c:  # fmt: skip
        assert probe_scheduler(c.scheduler_address) == c.scheduler_address
    spec = ROOT / "scenarios" / "sweep_small.toml"
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--scheduler", "foo"]) == 2
    assert "is not tcp://HOST:PORT" in capsys.readouterr().err
    assert not list((tmp_path / "o").glob("*.parquet"))
