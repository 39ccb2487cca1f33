"""Fuzz suite: hostile scenarios and certificates end in 0/1/2 within a bound, never pass forged.

Derandomised hypothesis (tests/conftest.py profile).  Each property runs a fast variant in
the default loop and a ``slow``-marked variant with more examples.
"""

from __future__ import annotations

import contextlib
import copy
import json
import time
from pathlib import Path

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lagproof.__main__ import load_scenario, main
from lagproof.certify import certify, check_certificate, exact_lyapunov, exact_phi_blocks
from lagproof.numbers import parse_exact

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios" / "example1.toml"
TEXT = SCEN.read_text()
#: Wall-clock bound per CLI run (generous: the machine is shared; typical runs < 1 s).
BOUND = 20.0

NUMBERS = st.one_of(
    st.sampled_from(
        [
            "1e-999999999",
            "1e999999999",
            "1e99999",
            "-0.0",
            "0",
            "1e-5000",
            "1e5000",
            "nan",
            "inf",
            "-inf",
            "0x7fffffff",
            "1_0.5",
            "1" * 120,
            "0." + "0" * 500 + "1",
            '"1/3"',
            '"1/0"',
            '"1e-999999999"',
            "true",
            "[]",
            "{}",
            "[[1]]",
            '"x"',
            "9" * 5000,
            "1e-13",
            "-1e-13",
            "1e300",
            "-2.5",
        ]
    ),
    st.integers(-(10**30), 10**30).map(str),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.integers(-999999, 999999).map(lambda e: f"1e{e}"),
)
_TOKENS = ["0.08", "1.4", "0.76", "0.12", "0.98", "0.86", "2.5", "0.97", "1.2", "4", "2", "8"]
EDITS = st.one_of(
    st.tuples(st.just("number"), st.sampled_from(_TOKENS), NUMBERS),
    st.tuples(
        st.just("key"),
        st.sampled_from(["K1", "K2", "beta", "edges", "N", "n", "form", "decimals", "scale"]),
        st.sampled_from(["K3", "k1", "N ", "P", "goal", "values", "H", "pinned", "x.y"]),
    ),
    st.tuples(
        st.just("append"),
        st.just(""),
        st.sampled_from(
            [
                "\n[lmi.extra]\n",
                '\nname = ["a"]\n',
                "\n[graph.sub]\nx = 1\n",
                "\nx = " + "[" * 70 + "]" * 70 + "\n",
                '\n[extra]\npinned = {"1" = 1, "01" = 2}\n',
            ]
        ),
    ),
    st.tuples(
        st.just("size"),
        st.just("N = 4"),
        st.sampled_from(["N = 300", "N = 5000", "N = 10000000000", "N = -1", "N = 0"]),
    ),
)


def _mutate(text: str, edits: list) -> str:
    for kind, a, b in edits:
        if kind == "append":
            text += b
        elif a in text:
            text = text.replace(a, b, 1)
    return text


def _run(args: list[str], capsys) -> tuple[int, str, float]:
    t0 = time.perf_counter()
    rc = main(args)
    dt = time.perf_counter() - t0
    cap = capsys.readouterr()
    return rc, cap.out + cap.err, dt


COUNTS: dict[str, int] = {}


def _scenario_property(tmp_path: Path, capsys, edits: list) -> None:
    COUNTS["scenario"] = COUNTS.get("scenario", 0) + 1
    path = tmp_path / "fuzz.toml"
    path.write_text(_mutate(TEXT, edits), encoding="utf-8")
    rc, out, dt = _run(
        ["certify", str(path), "--feasibility", "--out", str(tmp_path / "o.json")], capsys
    )
    assert rc in (0, 1, 2), out
    assert "Traceback" not in out and "internal error" not in out, out
    assert dt < BOUND, (dt, edits)


_FUZZ = settings(
    deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture], database=None
)


def _fz(n: int) -> settings:
    return settings(_FUZZ, max_examples=n)


@pytest.mark.slow
@_fz(120)
@given(edits=st.lists(EDITS, min_size=1, max_size=3))
def test_fuzz_scenarios(tmp_path, capsys, edits):
    _scenario_property(tmp_path, capsys, edits)


@pytest.mark.slow
@_fz(1000)
@given(edits=st.lists(EDITS, min_size=1, max_size=4))
def test_fuzz_scenarios_slow(tmp_path, capsys, edits):
    _scenario_property(tmp_path, capsys, edits)


@pytest.fixture(scope="module", autouse=True)
def _time_bound():
    """Refuse (exit 2) any route estimated above 5 s: the bound the fuzz runs must honour."""
    mp = pytest.MonkeyPatch()
    mp.setenv("LAGPROOF_MAX_SECONDS", "5")
    yield
    mp.undo()


@pytest.fixture(scope="module")
def cert_json(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("fz") / "c.json"
    assert main(["certify", str(SCEN), "--out", str(out)]) == 0
    return json.loads(out.read_text())


def _paths(d, prefix=()):
    yield prefix
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _paths(v, (*prefix, i))


JSON_VALUES = st.one_of(
    st.sampled_from(
        [
            "1e-999999999",
            "1e99999",
            "1/0",
            "-1/3",
            "0",
            "nan",
            "",
            "x",
            "ldl",
            "residual",
            "PH",
            "HP",
            "printed",
            "9" * 5000,
            "1/" + "7" * 4000,
        ]
    ),
    st.none(),
    st.booleans(),
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=False, allow_infinity=False),
    st.lists(st.sampled_from(["1", "0", "1/2"]), max_size=3),
    st.dictionaries(st.sampled_from(["a", "H"]), st.just("1"), max_size=2),
    st.fractions(max_denominator=10**6).map(str),
)


def _apply(d: dict, path: tuple, op: str, value) -> dict:
    d = copy.deepcopy(d)
    if not path:
        return {"wrapped": d} if op == "wrap" else d
    parent = d
    for k in path[:-1]:
        parent = parent[k]
    k = path[-1]
    if op == "delete":
        if isinstance(parent, dict):
            del parent[k]
        else:
            parent.pop(k)
    elif op == "add" and isinstance(parent, dict):
        parent["extra_field"] = value
    elif op == "wrap":
        parent[k] = [parent[k]]
    else:
        parent[k] = value
    return d


def _cert_property(tmp_path, capsys, cert_json, data) -> None:
    COUNTS["certificate"] = COUNTS.get("certificate", 0) + 1
    paths = list(_paths(cert_json))
    path = data.draw(st.sampled_from(paths))
    op = data.draw(st.sampled_from(["set", "set", "set", "delete", "add", "wrap"]))
    value = data.draw(JSON_VALUES)
    mutated = _apply(cert_json, path, op, value)
    f = tmp_path / "m.json"
    f.write_text(json.dumps(mutated), encoding="utf-8")
    rc, out, dt = _run(["certify", "--check", str(f), "--scenario", str(SCEN)], capsys)
    assert rc in (0, 1, 2), out
    assert "Traceback" not in out and "internal error" not in out, out
    assert dt < BOUND
    if rc == 0:  # accepted: must be the same certificate up to exact re-spelling
        from lagproof.certify import Certificate

        a = Certificate.from_json(mutated)
        b = Certificate.from_json(cert_json)
        assert a == b and a.stated_claim == b.stated_claim, (path, op, value)


@_fz(80)  # the deep run: test_fuzz_certificates_slow
@given(data=st.data())
def test_fuzz_certificates(tmp_path, capsys, cert_json, data):
    _cert_property(tmp_path, capsys, cert_json, data)


@pytest.mark.slow
@_fz(1500)
@given(data=st.data())
def test_fuzz_certificates_slow(tmp_path, capsys, cert_json, data):
    _cert_property(tmp_path, capsys, cert_json, data)


_TAMPER_FIELDS = [
    ("claim",),
    ("method",),
    ("format",),
    ("problem", "form"),
    ("problem", "lyapunov"),
    *[("problem", m, i, j) for m in ("H", "K1", "K2", "beta") for i in range(2) for j in range(2)],
]


@_fz(70)
@given(field=st.sampled_from(_TAMPER_FIELDS), value=JSON_VALUES)
def test_tamper_problem_or_claim_rejected(tmp_path, capsys, cert_json, field, value):
    """A single-field change of the problem or the claim is rejected by the CI gate."""
    COUNTS["tamper"] = COUNTS.get("tamper", 0) + 1
    mutated = _apply(cert_json, field, "set", value)
    orig = cert_json
    for k in field:
        orig = orig[k]
    same = value == orig
    if isinstance(value, str) and isinstance(orig, str) and len(field) > 2:
        # an exact re-spelling ("2/4" for "1/2") is the same problem (bounded parse!)
        with contextlib.suppress(ValueError):
            same = parse_exact(value, "v") == parse_exact(orig, "v")
    f = tmp_path / "t.json"
    f.write_text(json.dumps(mutated), encoding="utf-8")
    # against the scenario a changed problem or claim never passes; without a scenario
    # the default gate never passes either (self-consistency only: exit 1)
    for extra in (["--scenario", str(SCEN)], []):
        rc, out, _ = _run(["certify", "--check", str(f), *extra], capsys)
        assert rc in (0, 1, 2)
        assert "Traceback" not in out and "internal error" not in out, out
        if not same or not extra:
            assert rc != 0, (field, value, out)


def _mp_lambda_min(M) -> mpmath.mpf:
    Z, d = M.numer_denom()
    with mpmath.workdps(60):
        A = mpmath.matrix([[mpmath.mpf(int(x)) / int(d) for x in r] for r in Z.tolist()])
        return min(mpmath.eigsy(A, eigvals_only=True))


def _soundness(seed: int, scale: float) -> tuple[bool, bool]:
    COUNTS["soundness"] = COUNTS.get("soundness", 0) + 1
    sc = load_scenario(SCEN)
    prob = sc.problem
    base = np.array(_base_P(), dtype=float)
    rng = np.random.default_rng(seed)
    D = rng.standard_normal(base.shape)
    D = (D + D.T) / 2
    P = base + scale * D
    res = certify(prob, P, decimals=8)
    accepted = res.proven
    key = "soundness_accepted" if accepted else "soundness_refuted"
    COUNTS[key] = COUNTS.get(key, 0) + 1
    if accepted:
        c = res.certificate
        assert check_certificate(c, expected=prob).valid
        with mpmath.workdps(60):
            lam = min(_mp_lambda_min(B) for B in exact_phi_blocks(prob, c.P))
            assert (
                lam > mpmath.mpf(c.margin_lower_bound.numerator) / c.margin_lower_bound.denominator
            )
            from lagproof.certify import fmpq_matrix

            lp = _mp_lambda_min(fmpq_matrix(c.P))
            assert lp > mpmath.mpf(c.P_lower_bound.numerator) / c.P_lower_bound.denominator
            lq = _mp_lambda_min(exact_lyapunov(prob, c.P))
            assert lq > mpmath.mpf(c.Q_lower_bound.numerator) / c.Q_lower_bound.denominator
    return accepted, not accepted


_BASE: list = []


def _base_P():
    if not _BASE:
        from lagproof.lmi import maximise_margin

        prob = load_scenario(SCEN).problem
        r = maximise_margin(prob.H_float(), prob.gains(), lyapunov=prob.lyapunov)
        _BASE.append(r.P)
    return _BASE[0]


@_fz(12)  # the deep run: test_soundness_near_boundary_slow
@given(seed=st.integers(0, 10**6), scale=st.floats(0.05, 0.6))
def test_soundness_near_boundary(seed, scale):
    """Random P around the feasibility boundary: every accepted one holds at 60 digits."""
    _soundness(seed, scale)


@pytest.mark.slow
@_fz(200)
@given(seed=st.integers(0, 10**6), scale=st.floats(0.01, 1.0))
def test_soundness_near_boundary_slow(seed, scale):
    _soundness(seed, scale)


def test_huge_gain_feasibility_is_a_verdict(tmp_path, capsys):
    path = tmp_path / "k2.toml"
    path.write_text(TEXT.replace("scale = 0.12", "scale = 1e7"), encoding="utf-8")
    rc, out, _ = _run(["certify", str(path), "--feasibility", "--out", str(tmp_path / "o")], capsys)
    assert rc in (0, 1), out


def test_zz_report_counts():
    """Print how many examples each property tried (visible with -s / -rA)."""
    print("fuzz counts:", COUNTS)


def test_an_ldl_certificate_without_its_smallest_pivot_is_rejected(tmp_path, capsys):
    """Found by test_fuzz_certificates_slow: smallest_pivot set to null was accepted, though
    no certificate certify writes on the ldl route lacks it."""
    from lagproof.__main__ import main

    cert = tmp_path / "c.json"
    assert main(["certify", str(SCEN), "--out", str(cert)]) == 0
    d = json.loads(cert.read_text())
    assert d["method"] == "ldl" and d["smallest_pivot"] is not None
    d["smallest_pivot"] = None
    cert.write_text(json.dumps(d))
    capsys.readouterr()
    assert main(["certify", "--check", str(cert), "--scenario", str(SCEN)]) == 1
    assert "states its smallest pivot" in capsys.readouterr().out
