"""The ``--scheduler`` probe of a sweep: is an address a reachable Dask scheduler?

Holds :func:`probe_scheduler` (a bounded check -- TCP connect, Dask comm handshake, the
scheduler's ``identity`` reply -- run by :func:`lagproof.sweep.run_sweep` before it submits
anything), its time limit :data:`SCHEDULER_PROBE_SECONDS` and :class:`SchedulerError`
(exit 2 of ``python -m lagproof sweep``).  No equation of the paper is involved.
"""

from __future__ import annotations

import socket

__all__ = ["SCHEDULER_PROBE_SECONDS", "SchedulerError", "probe_scheduler"]

#: Seconds ``--scheduler`` may take to prove it is a Dask scheduler (connect, handshake,
#: identity) before the sweep is refused (exit 2).
SCHEDULER_PROBE_SECONDS = 10.0


class SchedulerError(ValueError):
    """``--scheduler`` is not the address of a reachable Dask scheduler (exit 2)."""


def probe_scheduler(address: str, timeout: float = SCHEDULER_PROBE_SECONDS) -> str:
    """Check, within ``timeout`` seconds, that ``address`` is a Dask scheduler.

    The address must be ``tcp://HOST:PORT`` (or ``tls://``); then a TCP connection, the
    Dask comm handshake and the scheduler's ``identity`` reply (``type == "Scheduler"``)
    must all arrive in time: a closed port, an HTTP server or a silent listener is
    refused at once or after ``timeout``, never waited on.

    Parameters
    ----------
    address : str
    timeout : float

    Returns
    -------
    str
        The scheduler's own address from its identity.

    Raises
    ------
    SchedulerError
        Naming the address, what failed and the fix.
    """
    import asyncio
    import re

    m = re.fullmatch(r"(tcp|tls)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})", address or "")
    if not m or not 0 < int(m.group(3)) < 65536:
        raise SchedulerError(
            f"--scheduler: {address!r} is not tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786, "
            "the address `dask scheduler` prints)"
        )
    host, port = m.group(2).strip("[]"), int(m.group(3))
    fix = "start one with `dask scheduler` (and `dask worker ADDRESS`), or omit --scheduler"
    try:  # the cheap part first: is anything listening?
        socket.create_connection((host, port), timeout=min(timeout, 5.0)).close()
    except OSError as exc:
        raise SchedulerError(f"--scheduler: nothing answers at {address} ({exc}); {fix}") from exc

    async def identity() -> dict:
        from distributed.comm import connect

        comm = await connect(address, timeout=timeout, handshake_overrides=None)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            await comm.close()

    from concurrent.futures import ThreadPoolExecutor

    try:  # a thread of its own: asyncio.run would fail inside a running event loop
        with ThreadPoolExecutor(1) as pool:
            ident = pool.submit(asyncio.run, asyncio.wait_for(identity(), timeout)).result()
    except Exception as exc:  # timeout, a protocol error: not a Dask scheduler
        why = "no Dask reply" if isinstance(exc, TimeoutError) else type(exc).__name__
        raise SchedulerError(
            f"--scheduler: {address} is not a Dask scheduler ({why} within {timeout:g} s); {fix}"
        ) from exc
    if not isinstance(ident, dict) or ident.get("type") != "Scheduler":
        raise SchedulerError(f"--scheduler: {address} answered, but not as a Dask scheduler; {fix}")
    return str(ident.get("address", address))
