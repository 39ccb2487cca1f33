r"""The paper as its own text: verbatim excerpts, the LaTeX converter, no hand-typed values.

* (a) every excerpt of :mod:`paper_repro.data` occurs verbatim (whitespace-insensitive)
  in its section of the paper's text; the text is read from ``LAGPROOF_PAPER_TEXT`` or
  ``<repository>/../shared/paper/``, and these tests are *skipped* (saying so) without it;
* (b) a tampered excerpt, or a paper text lacking one, is detected;
* (c) :mod:`paper_repro.latex` unit tests (the ``q_{i12}`` convention, errors on unknown
  constructs) and the parsed eq. (22) / Θ / Y against ``lagproof.planar_arm(2)``, exactly;
* (d) ``paper_repro/data.py`` holds no hand-typed printed number or formula, and every
  excerpt is actually parsed.
"""

from __future__ import annotations

import ast
import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import paper_repro.data as data
from lagproof.models import planar_arm
from lagproof.symbolic import compare_matrices
from paper_repro.latex import (
    parse,
    parse_side,
    parse_tree,
    split_relations,
    strip_unit,
    symbol_names,
)

DATA_PY = Path(data.__file__)


def _paper_text_or_skip() -> str:
    try:
        return data.paper_text()
    except FileNotFoundError as exc:
        # the message reads "paper text not found at <path>: set LAGPROOF_PAPER_TEXT ..."
        pytest.skip(str(exc))


def _assert_all_verbatim(text: str, excerpts=None) -> None:
    missing = data.missing_excerpts(text, excerpts)
    assert not missing, f"excerpts not verbatim in the paper: {missing}"


# --------------------------------------------------------------------------- (a) verbatim


def test_every_excerpt_occurs_verbatim_in_the_paper():
    text = _paper_text_or_skip()
    assert len(data.EXCERPTS) >= 40
    _assert_all_verbatim(text)


def test_paper_text_path_is_built_from_the_package_location(monkeypatch):
    monkeypatch.delenv(data.PAPER_TEXT_ENV, raising=False)
    repo = Path(data.__file__).resolve().parent.parent
    assert data.paper_text_path() == repo.parent / "shared" / "paper" / "000_d0f68fcc0ce569bb.txt"


def test_missing_paper_text_says_where_and_how(monkeypatch, tmp_path):
    monkeypatch.setenv(data.PAPER_TEXT_ENV, str(tmp_path / "absent.txt"))
    with pytest.raises(FileNotFoundError, match="LAGPROOF_PAPER_TEXT"):
        data.paper_text()


def test_env_var_points_to_the_text(monkeypatch, tmp_path):
    f = tmp_path / "paper.txt"
    f.write_text("Example 1 Consider four two-link x", encoding="utf-8")
    monkeypatch.setenv(data.PAPER_TEXT_ENV, str(f))
    assert data.paper_text() == "Example 1 Consider four two-link x"


# ------------------------------------------------------------------------- (b) tampering


def test_tampered_excerpt_is_detected():
    text = _paper_text_or_skip()
    e = data.EXCERPTS["ex1-p1"]
    # a changed digit
    bad = dataclasses.replace(e, text=e.text.replace("1.2487", "1.2488"))
    assert data.missing_excerpts(text, [bad]) == ["ex1-p1: not in sect4.ex1 (found anywhere)"]
    with pytest.raises(AssertionError, match="ex1-p1"):
        _assert_all_verbatim(text, [bad])
    # only runs of whitespace are normalised: removing a space is a change
    lead = data.EXCERPTS["ex1-leader"]
    squeezed = dataclasses.replace(lead, text=lead.text.replace("0.21 \\sin", "0.21\\sin"))
    assert data.missing_excerpts(text, [squeezed])
    # ... while a different run of whitespace is not
    spaced = dataclasses.replace(lead, text=lead.text.replace(" ", "\n  "))
    assert data.missing_excerpts(text, [spaced]) == []
    # the right text in the wrong section
    moved = dataclasses.replace(data.EXCERPTS["ex2-c1"], section="sect4.ex1")
    assert data.missing_excerpts(text, [moved]) == [
        "ex2-c1: not in sect4.ex1 (found elsewhere in the text)"
    ]


def test_tampering_is_detected_without_the_paper():
    """Runs everywhere: a synthetic 'paper' made of the anchors and the excerpts."""
    parts = []
    for sec, (start, end) in data.SECTIONS.items():
        body = [e.text for e in data.EXCERPTS.values() if e.section == sec]
        parts += [start, *body, end]
    text = "\n".join(parts)
    _assert_all_verbatim(text)
    bad = dataclasses.replace(data.EXCERPTS["ex1-h"], text=data.EXCERPTS["ex1-h"].text + " 1")
    with pytest.raises(AssertionError, match="ex1-h"):
        _assert_all_verbatim(text, [*data.EXCERPTS.values(), bad])
    with pytest.raises(AssertionError, match="anchors"):
        _assert_all_verbatim(text.replace("5 Conclusions", ""))


def test_paper_text_lacking_an_excerpt_fails_the_verbatim_check():
    text = _paper_text_or_skip()
    e = data.EXCERPTS["ex2-regressor"]
    norm = data.normalise_whitespace(text)
    cut = norm.replace(data.normalise_whitespace(e.text), "Y_i = (removed)")
    with pytest.raises(AssertionError, match="ex2-regressor"):
        _assert_all_verbatim(cut)


def test_excerpt_validation():
    with pytest.raises(ValueError, match="id"):
        data.Excerpt("Bad Id", "x", "sect4.ex1", "g")
    with pytest.raises(ValueError, match="section"):
        data.Excerpt("ok", "x", "sect9", "g")
    with pytest.raises(ValueError, match="text"):
        data.Excerpt("ok", "x", "sect4.ex1", "  ")
    with pytest.raises(KeyError, match="no excerpt"):
        data.excerpt_value("nope")


# ------------------------------------------------------------------------- (c) converter


def S(name: str) -> sp.Symbol:
    return sp.Symbol(name)


def test_q_i12_convention_is_the_sum_of_joints_and_matches_the_printed_definition():
    assert parse("q_{i12}") == S("q_{i1}") + S("q_{i2}")
    assert parse(r"\dot{q}_{i12}") == S(r"\dot{q}_{i1}") + S(r"\dot{q}_{i2}")
    assert parse(r"\dot q_{i12}") == parse(r"\dot{q}_{i12}")
    # no other base is expanded, and q_{i1} stays a symbol
    assert parse("v_{i12}") == S("v_{i12}")
    assert parse("q_{i1}") == S("q_{i1}")
    # the printed definition (quoted in data) is what the converter does
    m = re.fullmatch(
        r"(.+) and (.+) denote \$(.+)\$ and \$(.+)",
        data.normalise_whitespace(data.EXCERPTS["ex1-q12-convention"].text),
    )
    assert m is not None
    assert parse(m[1]) == parse(m[3]) and parse(m[2]) == parse(m[4])


def test_functions_with_and_without_parentheses():
    q2, dq1 = S("q_{i2}"), S(r"\dot{q}_{i1}")
    assert parse(r"\cos(q_{i2})") == sp.cos(q2) == parse(r"\cos q_{i2}")
    assert parse(r"\cos q_{i2}\dot q_{i1}") == sp.cos(q2) * dq1
    assert parse(r"\sin(0.82t)") == sp.sin(sp.Rational(41, 50) * S("t"))
    assert parse(r"\cos(0.6\pi t)") == sp.cos(sp.Rational(3, 5) * sp.pi * S("t"))


def test_symbols_numbers_fractions_powers():
    assert parse("1.2487") == sp.Rational(12487, 10000)  # exact, never a float
    assert parse(r"v_{i1}^*") == S("v_{i1}^*")
    assert parse(r"\dot{v}_{i1}^*") == S(r"\dot{v}_{i1}^*")
    assert parse(r"l_{c_{i1}}^2") == S("l_{c_{i1}}") ** 2
    assert parse(r"\frac{1}{3}m_{i1}l_{c_{i1}}^2") == S("m_{i1}") * S("l_{c_{i1}}") ** 2 / 3
    assert parse(r"2\Theta_{i2}\cos(q_{i2})") == 2 * S(r"\Theta_{i2}") * sp.cos(S("q_{i2}"))
    assert parse("1.2 + 0.2i") == sp.Rational(6, 5) + S("i") / 5
    assert parse(r"-\Theta_{i2}") == -S(r"\Theta_{i2}")
    assert parse(r"P_1") == S("P_{1}") and parse("I_4") == sp.eye(4)
    assert parse(r"8.5I_{20}") == sp.Rational(17, 2) * sp.eye(20)


def test_matrices_lists_transpose_kron_diag():
    m = parse(r"\begin{bmatrix} 1 & 0 \\ -1 & 2 \end{bmatrix}")
    assert m == sp.Matrix([[1, 0], [-1, 2]])
    assert parse(r"\begin{bmatrix} 1 & 0 \\ -1 & 2 \end{bmatrix}^T") == m.T
    assert parse("[1, 2]^T") == sp.Matrix([1, 2]) == parse("(1, 2)^T")
    assert parse("(-2.01, 1.9)") == sp.Matrix([[sp.Rational(-201, 100), sp.Rational(19, 10)]])
    k = parse(r"0.08(\text{diag}(1.4, 0.76) \otimes I_4)")
    d = sp.Rational(2, 25) * sp.diag(*([sp.Rational(7, 5)] * 4 + [sp.Rational(19, 25)] * 4))
    assert k == d  # the literal Kronecker order: joint factor outside, I_4 inside
    v = parse(r"0.6[0.25\sin(0.9t + 0.02i), 0.5\cos(0.6t + 0.03i)]^T")
    assert v.shape == (2, 1)
    assert (
        sp.simplify(v[0] - sp.Rational(3, 20) * sp.sin(sp.Rational(9, 10) * S("t") + S("i") / 50))
        == 0
    )
    cols = {"P_{1}": parse("[1, 2]^T"), "P_{2}": parse("(3, 4)^T")}
    assert parse("[P_1, P_2]", cols) == sp.Matrix([[1, 3], [2, 4]])


def test_relations_sides_units_and_page_breaks():
    assert split_relations(r"c_2 > \frac{\varepsilon}{2} = 0.49") == (
        ["c_2", r"\frac{\varepsilon}{2}", "0.49"],
        [">", "="],
    )
    assert parse_side(r"c_2 > \frac{\varepsilon}{2} = 0.49", 1) == S(r"\varepsilon") / 2
    assert parse_side(r"g = 9.8m/s^2", unit="m/s^2") == sp.Rational(49, 5)
    assert strip_unit(r"t \in [2.25, 80]s", "s") == r"t \in [2.25, 80]"
    with pytest.raises(ValueError, match="unit"):
        parse_side(r"\gamma = 0.8", unit="s")
    with pytest.raises(ValueError, match="side 5"):
        parse_side(r"\gamma = 0.8", 5)
    # the text file closes/reopens math mode at a page break: '$' carries no meaning
    assert parse(r"\text{diag}(0.97,$ $1.2)") == sp.diag(sp.Rational(97, 100), sp.Rational(6, 5))


@pytest.mark.parametrize(
    ("text", "token"),
    [
        (r"\alpha", r"\\alpha"),
        (r"\sqrt{2}", r"\\sqrt"),
        ("|x|", "'|'"),
        (r"\text{foo}(1)", "foo"),
        (r"\begin{pmatrix} 1 \end{pmatrix}", "pmatrix"),
        (r"\cos(x", "end of input"),
        ("a = b", "relation"),
        ("x^T", "scalar"),
        (r"\left( x \right)", r"\\left"),
        ("1.", "'.'"),
        (r"\sin^2 x", "powers of functions"),
        ("x^12", "braced"),
        ("[x]", "one-item"),
        (r"\begin{bmatrix} 1 & 2 \\ 3 \end{bmatrix}", "ragged"),
    ],
)
def test_unknown_or_invalid_constructs_raise_naming_the_token(text, token):
    with pytest.raises(ValueError, match=token):
        parse(text)


def test_unmapped_symbol_is_an_error():
    with pytest.raises(ValueError, match=r"'q_\{i3\}' has no entry"):
        parse("q_{i3}", {"q_{i1}": S("q1")})
    with pytest.raises(TypeError, match="text"):
        parse(3)  # type: ignore[arg-type]


def _arm_symbols():
    arm = planar_arm(2)
    reg = arm.regressor()
    names = {rf"\Theta_{{i{k + 1}}}": s for k, s in enumerate(reg.theta_symbols)}
    names.update({f"q_{{i{k + 1}}}": s for k, s in enumerate(arm.q)})
    names.update({rf"\dot{{q}}_{{i{k + 1}}}": s for k, s in enumerate(arm.dq)})
    names.update({f"v_{{i{k + 1}}}^*": s for k, s in enumerate(reg.xi)})
    names.update({rf"\dot{{v}}_{{i{k + 1}}}^*": s for k, s in enumerate(reg.dxi)})
    names.update({f"m_{{i{k}}}": arm.parameters[f"m{k}"] for k in (1, 2)})
    names.update({f"l_{{i{k}}}": arm.parameters[f"l{k}"] for k in (1, 2)})
    names.update({f"l_{{c_{{i{k}}}}}": arm.parameters[f"lc{k}"] for k in (1, 2)})
    names.update({f"J_{{i{k}}}": arm.parameters[f"J{k}"] for k in (1, 2)})
    names["g"] = arm.parameters["g"]
    return arm, reg, names


def test_parsed_eq22_equals_the_lagrangian_derivation_exactly():
    """The excerpts' M, C, G (parsed straight into planar_arm(2)'s symbols) are right."""
    arm, reg, names = _arm_symbols()
    for eid, derived in (
        ("ex1-eq22-m", reg.M_theta),
        ("ex1-eq22-c", reg.C_theta),
        ("ex1-eq22-g", reg.G_theta),
    ):
        comps = compare_matrices(derived, data.excerpt_value(eid, names), arm.q)
        assert all(c.equal for c in comps), eid
    # the test can fail: the Christoffel C is not the only C with the same torque
    wrong_C = parse(r"\begin{bmatrix} 0 & 0 \\ 0 & 0 \end{bmatrix}")
    assert not all(c.equal for c in compare_matrices(reg.C_theta, wrong_C, arm.q))


def test_parsed_theta_and_regressor_against_the_derivation():
    arm, reg, names = _arm_symbols()
    theta = data.excerpt_value("ex1-theta", names)
    assert [sp.expand(a - b) for a, b in zip(reg.theta, theta, strict=True)] == [0] * reg.d
    comps = compare_matrices(reg.Y, data.excerpt_value("ex2-regressor", names), arm.q)
    assert [(c.row, c.col) for c in comps if not c.equal] == [(0, 1), (1, 1)]


def test_derived_values_are_faithful_readings_of_the_excerpts():
    """The structured public values rebuild the parsed excerpts exactly."""
    t, i = S("t"), S("i")
    for eid, key in (("ex1-k1", "K1"), ("ex1-k2", "K2"), ("ex1-beta", "beta")):
        s, diag = data.EXAMPLE1[key]
        full = np.kron(np.diag(diag), np.eye(data.EXAMPLE1["N"])) * s
        assert np.allclose(np.array(data.excerpt_value(eid).tolist(), float), full, rtol=1e-15)
    for ex, eid in ((data.EXAMPLE1, "ex1-leader"), (data.EXAMPLE2, "ex2-leader")):
        spec, printed = ex["leader"], data.excerpt_value(eid, {"t": t})
        for tt in (0.0, 0.37, 2.9):
            f = [getattr(np, k) for k in spec["kind"]]
            ours = [
                o + a * fk(w * tt)
                for o, a, w, fk in zip(spec["offset"], spec["amp"], spec["freq"], f, strict=True)
            ]
            assert np.allclose(ours, [float(x.subs(t, tt)) for x in printed], rtol=1e-14)
    dist, printed = (
        data.EXAMPLE1["disturbance"],
        data.excerpt_value("ex1-disturbance", {"t": t, "i": i}),
    )
    for tt, ii in ((0.0, 1), (1.3, 4)):
        ours = [
            dist["scale"] * a * getattr(np, k)(w * tt + p * ii)
            for a, w, p, k in zip(
                dist["amp"], dist["freq"], dist["phase_per_agent"], dist["kind"], strict=True
            )
        ]
        assert np.allclose(ours, [float(x.subs({t: tt, i: ii})) for x in printed], rtol=1e-14)
    assert np.array_equal(data.EXAMPLE1["P"], data.EXAMPLE1["P"].T)
    assert data.EXAMPLE1["x0"].shape == (24,) and data.EXAMPLE2["x0"].shape == (36,)
    assert data.EXAMPLE2["Gamma_scale"] == 8.5 and data.EXAMPLE2["P_scale"] == 0.23


# --------------------------------------------------------------- (d) nothing hand-typed

#: sympy/numpy/math names that build a formula or a printed constant by hand.
_FORMULA_BUILDERS = {
    ("sp", "pi"), ("sp", "parse_expr"), ("sp", "symbols"), ("sp", "Float"), ("sp", "Integer"),
    ("np", "pi"), ("math", "pi"), ("np", "eye"), ("np", "diag"),
}  # fmt: skip
#: sympy functions: reading them (``x.has(sp.sin)``) is fine, calling them builds a formula
_CALLED_FUNCTIONS = {"cos", "sin", "exp", "sqrt", "tan"}
#: constructors that are fine on derived values but not on literals
_NO_LITERAL_ARGS = {"Rational", "Matrix", "diag", "eye", "array", "asarray", "sympify", "S"}
_FORMULA_STRING = re.compile(
    r"\d\.\d|\*\*|\w\s*\*\s*\w|\b(cos|sin|sqrt|exp)\s*\(|\b[A-Za-z]\w*\s*/\s*\d+\b"
)


def _is_symbol_name(s: str) -> bool:
    try:
        tree = parse_tree(s)
    except ValueError:
        return False
    return tree.op == "sym" and tree.args == (s,)


def hand_typed(source: str) -> list[str]:
    """Every place in ``source`` (Python) that types a printed number or formula by hand.

    Allowed: the arguments of ``Excerpt(...)`` (the paper's own text), docstrings,
    regular-expression patterns, the integers -1..2 (indices, joint numbers, sides),
    and strings that are a single symbol name of :mod:`paper_repro.latex`.
    """
    tree = ast.parse(source)
    skip: set[int] = set()
    for node in ast.walk(tree):
        # Excerpt(...) arguments and re.* patterns are allowed text
        if isinstance(node, ast.Call):
            f = node.func
            name = (
                f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
            )
            is_re = (
                isinstance(f, ast.Attribute)
                and isinstance(f.value, ast.Name)
                and f.value.id == "re"
            )
            if name == "Excerpt" or is_re:
                for a in [*node.args, *(k.value for k in node.keywords)]:
                    skip.update(id(n) for n in ast.walk(a))
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                skip.add(id(first.value))
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        where = f"line {getattr(node, 'lineno', '?')}"
        if isinstance(node, ast.Constant) and isinstance(node.value, bool):
            continue
        if isinstance(node, ast.Constant) and isinstance(node.value, float | complex):
            out.append(f"{where}: number literal {node.value!r}")
        elif (
            isinstance(node, ast.Constant)
            and isinstance(node.value, int)
            and not -1 <= node.value <= 2
        ):
            out.append(f"{where}: integer literal {node.value!r}")
        elif isinstance(node, ast.UnaryOp) and isinstance(node.operand, ast.Constant):
            continue
        elif isinstance(node, (ast.List, ast.Tuple, ast.Set)):
            nums = [
                e
                for e in node.elts
                if (isinstance(e, ast.Constant) and isinstance(e.value, int | float))
                or (isinstance(e, ast.UnaryOp) and isinstance(e.operand, ast.Constant))
            ]
            if len(nums) > 2:
                out.append(f"{where}: literal sequence of {len(nums)} numbers")
        elif isinstance(node, (ast.Constant, ast.JoinedStr)) and (
            isinstance(node, ast.JoinedStr) or isinstance(node.value, str)
        ):
            if isinstance(node, ast.JoinedStr):
                # placeholders read as 'x' (an f-string building e.g. q_{i<k>})
                s = "".join(v.value if isinstance(v, ast.Constant) else "x" for v in node.values)
                skip.update(id(v) for v in node.values)
            else:
                s = node.value
            if "\\" in s and not _is_symbol_name(s):
                out.append(f"{where}: LaTeX outside an Excerpt {s!r}")
            elif _FORMULA_STRING.search(s) and not _is_symbol_name(s):
                out.append(f"{where}: formula-like string {s!r}")
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            if (node.value.id, node.attr) in _FORMULA_BUILDERS:
                out.append(f"{where}: {node.value.id}.{node.attr} builds a formula by hand")
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            if node.func.attr in _CALLED_FUNCTIONS:
                out.append(f"{where}: calling {node.func.attr}(...) builds a formula by hand")
            elif node.func.attr in _NO_LITERAL_ARGS and any(
                isinstance(a, ast.Constant | ast.List | ast.Tuple) for a in node.args
            ):
                out.append(f"{where}: {node.func.attr}(...) of a literal")
        elif isinstance(node, ast.BinOp):
            for side in (node.left, node.right):
                if (
                    isinstance(side, ast.Call)
                    and isinstance(side.func, ast.Attribute)
                    and side.func.attr in ("Symbol", "cos", "sin", "Rational")
                ):
                    out.append(f"{where}: arithmetic on {side.func.attr}(...) builds a formula")
    return out


def test_data_py_types_no_printed_number_or_formula_by_hand():
    found = hand_typed(DATA_PY.read_text(encoding="utf-8"))
    assert found == [], "\n".join(found)


@pytest.mark.parametrize(
    "snippet",
    [
        'EX = {"P": np.array([[1.2487, -0.1094]])}',
        "H = [[1, 0, 0, 0], [0, 2, 0, -1]]",
        'THETA = ("m2*lc2", "m2*l1*lc2")',
        'REG = "(2*dv1 + dv2)*cos(q2)"',
        'LC = "l1/2"',
        'TEX = r"\\frac{1}{2}l_{i1}"',
        "G = sp.cos(q2) * T2",
        'Z = sp.Symbol("T2") * sp.Symbol("q2")',
        "N = 4",
        'E = sp.Rational("0.23")',
        "F = np.pi * 0.6",
    ],
)
def test_hand_typed_detector_can_fail(snippet):
    assert hand_typed(snippet), snippet


def test_hand_typed_detector_allows_excerpts_and_symbol_names():
    ok = (
        'E = Excerpt("ex1-g", "Sect. 4", "sect4.ex1", r"g = 9.8m/s^2", unit="m/s^2")\n'
        'n = parse(x, {r"\\gamma": 1})\n'
        'k = [f"q_{{i{k}}}" for k in (1, 2)]\n'
    )
    assert hand_typed(ok) == []


def test_every_excerpt_is_parsed_when_data_is_imported():
    """Import paper_repro.data in a fresh interpreter that records what the converter reads."""
    code = r"""
import json, paper_repro.latex as L
seen = []
for name in ("split_relations", "parse", "parse_tree"):
    f = getattr(L, name)
    def wrap(text, *a, _f=f, **k):
        seen.append(text)
        return _f(text, *a, **k)
    setattr(L, name, wrap)
import paper_repro.data as D
used = sorted(e.id for e in D.EXCERPTS.values()
              if any(D.normalise_whitespace(L.strip_unit(e.text, e.unit) if e.unit else e.text)
                     in D.normalise_whitespace(s) for s in seen)
              or e.side is None)
print(json.dumps({"all": sorted(D.EXCERPTS), "used": used}))
"""
    root = DATA_PY.parent.parent
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    res = json.loads(out.stdout)
    assert set(res["all"]) - set(res["used"]) == set()


def test_symbol_names_of_the_regressor_are_all_mapped():
    names = symbol_names(data.EXCERPTS["ex2-regressor"].side_text())
    assert names <= set(data.AGENT_NAMES)
    assert r"\dot{v}_{i2}^*" in names and "v_{i1}^*" in names
