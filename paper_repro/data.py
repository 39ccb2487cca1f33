r"""The paper as data: every printed formula, matrix and number the reproduction uses.

Everything printed is stored **once, as the paper's own text**: an :class:`Excerpt`
holds the LaTeX exactly as it stands in the paper's text file, with a stable
``id`` that claims can cite.  Every public value below (``EXAMPLE1``,
``EXAMPLE2``, ``H_PRINTED``, ``PRINTED_EQ22``, ...) is *derived* by parsing those
excerpts with :mod:`paper_repro.latex`; no printed expression or number is typed
here a second time.  ``tests/paper/test_verbatim.py`` checks that every excerpt occurs
verbatim (whitespace-insensitive) in the paper's text and that this module holds
no hand-typed printed value.  The values are the paper's values *to compare
against or to start from*; no reproduced result is ever stored here.  Where the
paper leaves something unspecified, the choice is recorded in
:data:`UNSPECIFIED` with a reason.

The paper's text is not redistributed: :func:`paper_text` reads it from the
environment variable ``LAGPROOF_PAPER_TEXT`` or from
``<repository>/../shared/paper/000_d0f68fcc0ce569bb.txt`` (both named once, by
:data:`paper_repro.paper.PAPER`).

Conventions
-----------
Agents are numbered ``i = 1..N`` in the paper and ``0..N-1`` in arrays.
Joint angles are measured from the horizontal (the printed gravity vector has
``cos q1`` and ``cos(q1 + q2)``), gravity acts in the plane of motion.
Per-agent formulas drop the agent index: the paper's ``\Theta_{i1}``,
``q_{i1}``, ``\dot{q}_{i1}``, ``v_{i1}^*``, ``\dot{v}_{i1}^*``, ``m_{i1}``,
``l_{i1}``, ``l_{c_{i1}}``, ``J_{i1}`` become the names ``T1, q1, dq1, v1, dv1,
m1, l1, lc1, J1`` (:data:`AGENT_NAMES`); ``q_{i12}`` is ``q1 + q2`` as the paper
defines it (excerpt ``ex1-q12-convention``, checked against the converter at
import).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from paper_repro.latex import (
    evaluate,
    parse,
    parse_side,
    parse_tree,
    split_relations,
    strip_unit,
    symbol_names,
)
from paper_repro.outline import anchors
from paper_repro.paper import PAPER
from paper_repro.perturbation import maybe_perturbed
from paper_repro.quotes import normalise as normalise_whitespace

__all__ = [
    "AGENT_NAMES",
    "EXAMPLE1",
    "EXAMPLE2",
    "EXCERPTS",
    "FIG8_WINDOWS",
    "H_PRINTED",
    "PAPER_TEXT_ENV",
    "PRINTED_ASSUMPTIONS",
    "PRINTED_EQ22",
    "PRINTED_REGRESSOR_EX2",
    "PRINTED_THETA",
    "SECTIONS",
    "UNSPECIFIED",
    "Excerpt",
    "example_arm_parameters",
    "excerpt_value",
    "missing_excerpts",
    "normalise_whitespace",
    "paper_text",
    "paper_text_path",
]

# ------------------------------------------------------------------------ the paper's text

#: Environment variable naming the paper's text file (overrides the default location).
PAPER_TEXT_ENV = PAPER.text_env


def paper_text_path() -> Path:
    """Where the paper's text is looked for.

    Returns
    -------
    pathlib.Path
        ``$LAGPROOF_PAPER_TEXT`` if set, else ``<repository>/../shared/paper/<file>``
        with ``<repository>`` the directory holding the ``paper_repro`` package (not
        the working directory); :meth:`paper_repro.paper.Paper.text_path` of
        :data:`~paper_repro.paper.PAPER`.  The file may not exist.
    """
    return PAPER.text_path()


def paper_text() -> str:
    """The paper's text (UTF-8), read from :func:`paper_text_path`.

    Returns
    -------
    str

    Raises
    ------
    FileNotFoundError
        If the file is not there; the message says where it was looked for and how
        to point to it (``LAGPROOF_PAPER_TEXT``).
    """
    return PAPER.read_text()


# ------------------------------------------------------------------------------ excerpts

#: Parts of the paper an excerpt must lie in: ``(start anchor, end anchor)``, both verbatim
#: text of the paper; the span is from the first occurrence of the start anchor to the
#: first occurrence of the end anchor after it.  From the paper's one outline
#: (``outline.toml``, the parts with ``starts`` / ``ends``).
SECTIONS = anchors(PAPER)


@dataclass(frozen=True)
class Excerpt:
    r"""One printed item, as the paper's own text.

    Parameters
    ----------
    id : str
        Stable identifier for citations (lower case, digits, ``-``).
    where : str
        Human-readable location in the paper.
    section : str
        Key of :data:`SECTIONS`: the part of the paper the text must occur in.
    text : str
        The LaTeX exactly as in the paper's text file (whitespace may differ).
    side : int or None
        Which side of ``text``'s relation chain (:func:`paper_repro.latex.split_relations`)
        holds the printed value (``-1``: the last); ``None`` for an excerpt quoted for a
        definition that is checked rather than parsed as a value.
    unit : str or None
        A printed unit ending ``text`` (``"m/s^2"``), removed before parsing.
    """

    id: str
    where: str
    section: str
    text: str
    side: int | None = -1
    unit: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not re.fullmatch(r"[a-z0-9]+(-[a-z0-9]+)*", self.id):
            raise ValueError(f"id must be lower-case words joined by '-', got {self.id!r}")
        if self.section not in SECTIONS:
            raise ValueError(f"section must be one of {list(SECTIONS)}, got {self.section!r}")
        if not isinstance(self.text, str) or not self.text.strip():
            raise ValueError(f"text of excerpt {self.id!r} must be a non-empty str")
        if self.side is not None and not isinstance(self.side, int):
            raise TypeError(f"side of excerpt {self.id!r} must be an int or None")

    def value(self, symbols=None):
        """The printed value: :func:`paper_repro.latex.parse_side` of :attr:`text`.

        Parameters
        ----------
        symbols : mapping of str to sympy object, optional
            Paper symbol names to sympy objects (see :mod:`paper_repro.latex`).

        Returns
        -------
        sympy.Expr or sympy.Matrix
        """
        if self.side is None:
            raise ValueError(f"excerpt {self.id!r} is a quoted definition, not a value")
        return parse_side(self.text, self.side, symbols, self.unit)

    def side_text(self, k: int | None = None) -> str:
        """Raw text of side ``k`` (default :attr:`side`) of the relation chain."""
        sides, _ = split_relations(_strip_unit(self.text, self.unit))
        return sides[self.side if k is None else k]


def _strip_unit(text: str, unit: str | None) -> str:
    return text if unit is None else strip_unit(text, unit)


_E1, _E2 = "sect4.ex1", "sect4.ex2"
_EX1 = "Sect. 4, Example 1"
_EX2 = "Sect. 4, Example 2"

_EXCERPT_LIST = (
    # ---------------------------------------------------------------- Example 1, eq. (22)
    Excerpt(
        "ex1-eq22-m",
        f"{_EX1}, eq. (22): inertia matrix M_i(q_i)",
        _E1,
        r"M_i(q_i) = \begin{bmatrix} \Theta_{i1} + 2\Theta_{i2} \cos(q_{i2}) & \Theta_{i3} + "
        r"\Theta_{i2} \cos(q_{i2}) \\ \Theta_{i3} + \Theta_{i2} \cos(q_{i2}) & \Theta_{i3} "
        r"\end{bmatrix}",
    ),
    Excerpt(
        "ex1-eq22-c",
        f"{_EX1}, eq. (22): Coriolis/centrifugal matrix C_i(q_i, q̇_i)",
        _E1,
        r"C_i(q_i, \dot{q}_i) = \begin{bmatrix} -\Theta_{i2} \sin(q_{i2})\dot{q}_{i2} & "
        r"-\Theta_{i2}\dot{q}_{i12} \sin(q_{i2}) \\ \Theta_{i2} \sin(q_{i2})\dot{q}_{i1} & 0 "
        r"\end{bmatrix}",
    ),
    Excerpt(
        "ex1-eq22-g",
        f"{_EX1}, eq. (22): gravity vector G_i(q_i)",
        _E1,
        r"G_i(q_i) = \begin{bmatrix} \Theta_{i4}g \cos(q_{i1}) + \Theta_{i5}g \cos(q_{i12}) \\ "
        r"\Theta_{i5}g \cos(q_{i12}) \end{bmatrix}",
    ),
    Excerpt(
        "ex1-theta",
        f"{_EX1}: grouped parameters Θ_i1..Θ_i5",
        _E1,
        r"\begin{bmatrix} \Theta_{i1} \\ \Theta_{i2} \\ \Theta_{i3} \\ \Theta_{i4} \\ "
        r"\Theta_{i5} \end{bmatrix} = \begin{bmatrix} m_{i1}l_{c_{i1}}^2 + m_{i2}(l_{i1}^2 + "
        r"l_{c_{i2}}^2) + J_{i1} + J_{i2} \\ m_{i2}l_{i1}l_{c_{i2}} \\ m_{i2}l_{c_{i2}}^2 + "
        r"J_{i2} \\ m_{i1}l_{c_{i1}} + m_{i2}l_{i1} \\ m_{i2}l_{c_{i2}} \end{bmatrix}",
    ),
    Excerpt(
        "ex1-q12-convention",
        f"{_EX1}, after Θ: definition of q_{{i12}} and q̇_{{i12}}",
        _E1,
        r"q_{i12} and \dot{q}_{i12} denote $q_{i1} + q_{i2}$ and $\dot{q}_{i1} + \dot{q}_{i2}",
        side=None,
    ),
    Excerpt("ex1-lc1", f"{_EX1}: centre of mass of link 1", _E1, r"l_{c_{i1}} = \frac{1}{2}l_{i1}"),
    Excerpt("ex1-lc2", f"{_EX1}: centre of mass of link 2", _E1, r"l_{c_{i2}} = \frac{1}{2}l_{i2}"),
    Excerpt("ex1-g", f"{_EX1}: acceleration of gravity", _E1, r"g = 9.8m/s^2", unit="m/s^2"),
    Excerpt(
        "ex1-j1",
        f"{_EX1}: moment of inertia of link 1",
        _E1,
        r"J_{i1} = \frac{1}{3}m_{i1}l_{c_{i1}}^2",
    ),
    Excerpt(
        "ex1-j2",
        f"{_EX1}: moment of inertia of link 2",
        _E1,
        r"J_{i2} = \frac{1}{3}m_{i2}l_{c_{i2}}^2",
    ),
    # ------------------------------------------------------------ Example 1, graph and data
    Excerpt(
        "ex1-h",
        f"{_EX1}: H = L + B of the graph of Fig. 1 (also Example 2)",
        _E1,
        r"H = \begin{bmatrix} 1 & 0 & 0 & 0 \\ 0 & 2 & 0 & -1 \\ 0 & -1 & 1 & 0 \\ -1 & 0 & -1 & "
        r"2 \end{bmatrix}",
    ),
    Excerpt(
        "ex1-leader",
        f"{_EX1}: leader joint angles q_0(t) (rad)",
        _E1,
        r"q_0(t) = [0.21 \sin(0.82t), 0.2 + 0.26 \cos(0.5t)]^T",
    ),
    Excerpt(
        "ex1-disturbance",
        f"{_EX1}: time-varying disturbance f_i",
        _E1,
        r"f_i = 0.6[0.25\sin(0.9t + 0.02i), 0.5\cos(0.6t + 0.03i)]^T",
    ),
    Excerpt(
        "ex1-x0",
        f"{_EX1}: initial values [q_i(0), q̇_i(0), f̂_i(0)], i = 1..4",
        _E1,
        r"[-1.7327, 1.4017, -1.2887, -1.8803, 0.9257, 0.1361, -0.9059, -0.5362, -1.9585, 1.5468, "
        r"1.4541, -0.9930, 0.2679, -1.3729, 0.3675, -0.6856, 0.6245, 1.4445, 0.2605, 1.9119, "
        r"1.1573, -1.3996, 1.3221, -1.2425]^T",
    ),
    Excerpt("ex1-x0-interval", f"{_EX1}: 'in (-2.01, 1.9)'", _E1, r"(-2.01, 1.9)"),
    Excerpt("ex1-m1", f"{_EX1}: mass of link 1", _E1, r"m_{i1} = 1.2 + 0.2i"),
    Excerpt("ex1-m2", f"{_EX1}: mass of link 2", _E1, r"m_{i2} = 1.4 + 0.12i"),
    Excerpt("ex1-l1", f"{_EX1}: length of link 1", _E1, r"l_{i1} = 1.8 + 0.08i"),
    Excerpt("ex1-l2", f"{_EX1}: length of link 2", _E1, r"l_{i2} = 2.3 + 0.04i"),
    Excerpt("ex1-gamma", f"{_EX1}: adaptation gain γ of eq. (9)", _E1, r"\gamma = 0.8"),
    Excerpt(
        "ex1-k1",
        f"{_EX1}: gain K_1",
        _E1,
        r"K_1 = 0.08(\text{diag}(1.4, 0.76) \otimes I_4)",
    ),
    Excerpt(
        "ex1-k2",
        f"{_EX1}: gain K_2",
        _E1,
        r"K_2 = 0.12(\text{diag}(0.98, 0.86) \otimes I_4)",
    ),
    Excerpt(
        "ex1-beta",
        f"{_EX1}: gain β (split over a page break in the text file)",
        _E1,
        r"\beta = 2.5 (\text{diag}(0.97,$ $1.2) \otimes I_4)",
    ),
    Excerpt("ex1-p", f"{_EX1}: P from its printed columns", _E1, r"P = [P_1, P_2, P_3, P_4]"),
    Excerpt(
        "ex1-p1", f"{_EX1}: column P_1 of P", _E1, r"P_1 = [1.2487, -0.1094, -0.0097, -0.2822]^T"
    ),
    Excerpt(
        "ex1-p2",
        f"{_EX1}: column P_2 of P (printed with parentheses)",
        _E1,
        r"P_2 = (-0.1094, 1.5542, -0.2964, -0.1155)^T",
    ),
    Excerpt(
        "ex1-p3", f"{_EX1}: column P_3 of P", _E1, r"P_3 = [-0.0097, -0.2964, 1.1582, -0.3607]^T"
    ),
    Excerpt(
        "ex1-p4", f"{_EX1}: column P_4 of P", _E1, r"P_4 = [-0.2822, -0.1155, -0.3607, 1.6041]^T"
    ),
    Excerpt(
        "ex1-lambda-min-phi",
        f"{_EX1}: smallest eigenvalue of Φ",
        _E1,
        r"\lambda_1(\Phi) = 0.0061 > 0",
        side=1,
    ),
    # ------------------------------------------------------------------------- Example 2
    Excerpt(
        "ex2-regressor",
        f"{_EX2}: dynamic regressor Y_i (printed transposed)",
        _E2,
        r"Y_i = \begin{bmatrix} \dot{v}_{i1}^* & 0 \\ (2\dot{v}_{i1}^* + \dot{v}_{i2}^*)"
        r"\cos(q_{i2}) - (v_{i1}^*\dot{q}_{i2} + \dot{v}_{i2}^*\dot{q}_{i12})\sin(q_{i2}) & "
        r"v_{i1}^*\cos(q_{i2}) + v_{i1}^*\dot{q}_{i1}\sin(q_{i2}) \\ \dot{v}_{i2}^* & "
        r"\dot{v}_{i1}^* + \dot{v}_{i2}^* \\ g\cos(q_{i1}) & 0 \\ g\cos(q_{i12}) & "
        r"g\cos(q_{i12}) \end{bmatrix}^T",
    ),
    Excerpt(
        "ex2-leader",
        f"{_EX2}: leader joint angles q_0(t) (rad)",
        _E2,
        r"q_0(t) = [0.25 \cos(0.6\pi t), 0.375 \sin(0.6\pi t)]^T",
    ),
    Excerpt(
        "ex2-x0",
        f"{_EX2}: initial values [q_i(0), q̇_i(0), Θ̂_i(0)], i = 1..4",
        _E2,
        r"[2.3895, 2.8473, 2.5136, 0.3347, 1.0456, 0.7612, 0.9899, 2.8565, 1.6351, 2.1979, "
        r"2.4572, 0.5673, 2.6287, 0.3943, 2.1863, 2.1422, 2.1089, 0.4736, 1.3482, 1.5246, "
        r"1.5854, 2.5072, 1.9976, 2.3563, 1.5875, 2.7765, 0.2867, 1.6163, 0.8886, 1.4465, "
        r"2.0176, 0.6831, 1.8029, 1.0133, 2.5664, 0.4735]^T",
    ),
    Excerpt("ex2-x0-interval", f"{_EX2}: 'in (0.1, 1.5)'", _E2, r"(0.1, 1.5)"),
    Excerpt("ex2-p", f"{_EX2}: Lyapunov matrix P", _E2, r"P = 0.23I_4"),
    Excerpt("ex2-epsilon", f"{_EX2}: ε of Theorem 2", _E2, r"\varepsilon = 0.98"),
    Excerpt("ex2-gamma", f"{_EX2}: adaptation gain Γ of eq. (15)", _E2, r"\Gamma = 8.5I_{20}"),
    Excerpt("ex2-m1", f"{_EX2}: mass of link 1", _E2, r"m_{i1} = 1.2 + 0.31i"),
    Excerpt("ex2-m2", f"{_EX2}: mass of link 2", _E2, r"m_{i2} = 1.1 + 0.25i"),
    Excerpt("ex2-l1", f"{_EX2}: length of link 1", _E2, r"l_{i1} = 1.3 + 0.33i"),
    Excerpt("ex2-l2", f"{_EX2}: length of link 2", _E2, r"l_{i2} = 2.5 + 0.15i"),
    Excerpt("ex2-c1", f"{_EX2}: gain c_1", _E2, r"c_1 = 0.73"),
    Excerpt("ex2-c2", f"{_EX2}: gain c_2", _E2, r"c_2 = 0.56"),
    Excerpt(
        "ex2-c1-threshold",
        f"{_EX2}: Theorem 2 bound on c_1",
        _E2,
        r"c_1 > \frac{\lambda_N(P^2)}{\varepsilon\lambda_1(Q)} = 0.2846",
    ),
    Excerpt(
        "ex2-c2-threshold",
        f"{_EX2}: Theorem 2 bound on c_2",
        _E2,
        r"c_2 > \frac{\varepsilon}{2} = 0.49",
    ),
    Excerpt(
        "fig8-full",
        "Fig. 8 caption: time window of the portraits",
        _E2,
        r"t \in [2.25, 80]s",
        unit="s",
    ),
    Excerpt(
        "fig8-late",
        "Fig. 8 caption: window of the purple circles",
        _E2,
        r"t \in [67.5, 80]s",
        unit="s",
    ),
)

#: Every stored excerpt by id, in the paper's order.
EXCERPTS: dict[str, Excerpt] = {}
for _e in _EXCERPT_LIST:
    if _e.id in EXCERPTS:
        raise ValueError(f"duplicate excerpt id {_e.id!r}")
    EXCERPTS[_e.id] = _e


def excerpt_value(excerpt_id: str, symbols=None):
    """Parsed printed value of the excerpt ``excerpt_id`` (see :meth:`Excerpt.value`).

    Parameters
    ----------
    excerpt_id : str
        A key of :data:`EXCERPTS`.
    symbols : mapping, optional
        Paper symbol names to sympy objects.

    Returns
    -------
    sympy.Expr or sympy.Matrix

    Raises
    ------
    KeyError
        For an unknown id.
    """
    if excerpt_id not in EXCERPTS:
        raise KeyError(f"no excerpt {excerpt_id!r}; known: {sorted(EXCERPTS)}")
    return EXCERPTS[excerpt_id].value(symbols)


def missing_excerpts(text: str, excerpts=None) -> list[str]:
    """Ids of the excerpts that do not occur verbatim in their section of ``text``.

    Both sides are compared after :func:`normalise_whitespace` and nothing else.

    Parameters
    ----------
    text : str
        The paper's text (:func:`paper_text`).
    excerpts : iterable of Excerpt, optional
        Default: all of :data:`EXCERPTS`.

    Returns
    -------
    list of str
        Ids, each with the reason, e.g. ``"ex1-h: not in sect4.ex1"``; empty if all occur.
    """
    norm = normalise_whitespace(text)
    out = []
    for e in EXCERPTS.values() if excerpts is None else excerpts:
        start_anchor, end_anchor = SECTIONS[e.section]
        a = norm.find(normalise_whitespace(start_anchor))
        b = norm.find(normalise_whitespace(end_anchor), a + 1) if a >= 0 else -1
        if a < 0 or b < 0:
            out.append(f"{e.id}: anchors of section {e.section} not found")
            continue
        if normalise_whitespace(e.text) not in norm[a:b]:
            where = "elsewhere in the text" if normalise_whitespace(e.text) in norm else "anywhere"
            out.append(f"{e.id}: not in {e.section} (found {where})")
    return out


# ------------------------------------------------------------ paper names → check names

#: Paper symbol names (see :mod:`paper_repro.latex`) → names used by the checks; the agent
#: index ``i`` is dropped because every per-agent formula holds for each ``i`` alike.
AGENT_NAMES = {
    # Θ_i1..Θ_id: as many as the printed Θ vector has (excerpt ex1-theta), T1..Td
    **{
        name: "T" + re.fullmatch(r"\\Theta_\{i(\d+)\}", name).group(1)
        for name in sorted(symbol_names(EXCERPTS["ex1-theta"].side_text(0)))
    },
    **{f"q_{{i{k}}}": f"q{k}" for k in (1, 2)},
    **{rf"\dot{{q}}_{{i{k}}}": f"dq{k}" for k in (1, 2)},
    **{f"v_{{i{k}}}^*": f"v{k}" for k in (1, 2)},
    **{rf"\dot{{v}}_{{i{k}}}^*": f"dv{k}" for k in (1, 2)},
    **{f"m_{{i{k}}}": f"m{k}" for k in (1, 2)},
    **{f"l_{{i{k}}}": f"l{k}" for k in (1, 2)},
    **{f"l_{{c_{{i{k}}}}}": f"lc{k}" for k in (1, 2)},
    **{f"J_{{i{k}}}": f"J{k}" for k in (1, 2)},
    "g": "g",
}
_AGENT = {k: sp.Symbol(v) for k, v in AGENT_NAMES.items()}
_t, _i = sp.Symbol("t"), sp.Symbol("i")
_TIME = {"t": _t}
_TIME_AGENT = {"t": _t, "i": _i}


def _lhs_is(excerpt_id: str, name: str) -> None:
    """Fail loudly if the excerpt does not define the paper symbol ``name``."""
    lhs = parse(EXCERPTS[excerpt_id].side_text(0))
    if lhs != sp.Symbol(name):
        raise ValueError(f"excerpt {excerpt_id!r} defines {lhs}, expected {name}")


def _sstr(e: sp.Expr) -> str:
    return sp.sstr(e)


def _check_sum_convention() -> None:
    """The converter's ``q_{i12}`` rule must be the paper's printed definition."""
    text = EXCERPTS["ex1-q12-convention"].text
    m = re.fullmatch(r"(.+) and (.+) denote \$(.+)\$ and \$(.+)", normalise_whitespace(text))
    if m is None:
        raise ValueError(
            "excerpt ex1-q12-convention no longer has the form 'a and b denote c and d'"
        )
    short_q, short_dq, full_q, full_dq = m.groups()
    for short, full in ((short_q, full_q), (short_dq, full_dq)):
        if sp.expand(parse(short) - parse(full)) != 0:
            raise ValueError(f"converter reads {short!r} differently from the printed {full!r}")


_check_sum_convention()

# ---------------------------------------------------------------- printed formulas (sstr)


def _matrix_strings(m: sp.Matrix) -> tuple[tuple[str, ...], ...]:
    return tuple(tuple(_sstr(m[r, c]) for c in range(m.cols)) for r in range(m.rows))


def _theta() -> tuple[str, ...]:
    e = EXCERPTS["ex1-theta"]
    lhs = parse(e.side_text(0), _AGENT)
    if list(lhs) != [sp.Symbol(f"T{k}") for k in range(1, lhs.rows + 1)] or lhs.cols != 1:
        raise ValueError(f"ex1-theta: left side is {list(lhs)}, expected Θ_i1..Θ_id in order")
    rhs = e.value(_AGENT)
    return tuple(_sstr(x) for x in rhs)


#: Printed grouped parameters Θ_i1..Θ_i5 of Example 1 (excerpt ``ex1-theta``), as
#: sympy-parsable strings in the names m1, m2, l1, l2, lc1, lc2, J1, J2.
PRINTED_THETA = _theta()

#: Printed eq. (22) matrices (excerpts ``ex1-eq22-m/-c/-g``) in the names T1..T5, q1, q2,
#: dq1, dq2, g; ``q_{i12}`` is q1 + q2 and ``\dot q_{i12}`` is dq1 + dq2 as the paper defines.
PRINTED_EQ22 = {
    "M": _matrix_strings(excerpt_value("ex1-eq22-m", _AGENT)),
    "C": _matrix_strings(excerpt_value("ex1-eq22-c", _AGENT)),
    "G": tuple(_sstr(x) for x in excerpt_value("ex1-eq22-g", _AGENT)),
}

#: Printed regressor of Example 2 (excerpt ``ex2-regressor``) as Y_i (2 x 5): the printed
#: ``^T`` is applied by the parser; v1, v2 stand for v*_{i1}, v*_{i2}, dv1, dv2 for v̇*.
PRINTED_REGRESSOR_EX2 = _matrix_strings(excerpt_value("ex2-regressor", _AGENT))


def _assumptions() -> dict[str, str]:
    out = {}
    for eid, name in (
        ("ex1-lc1", "l_{c_{i1}}"),
        ("ex1-lc2", "l_{c_{i2}}"),
        ("ex1-j1", "J_{i1}"),
        ("ex1-j2", "J_{i2}"),
    ):
        _lhs_is(eid, name)
        out[AGENT_NAMES[name]] = _sstr(excerpt_value(eid, _AGENT))
    return out


#: Printed link assumptions of Example 1 (excerpts ``ex1-lc1/-lc2/-j1/-j2``), name → formula
#: in the names m1, m2, l1, l2, lc1, lc2 (``J`` is printed in terms of ``lc``).
PRINTED_ASSUMPTIONS = _assumptions()

# ------------------------------------------------------------------ numbers and vectors


def _float(x) -> float:
    """Float of an exact printed number (one rounding of the exact value)."""
    x = sp.sympify(x)
    if not x.is_number or not x.is_real:
        raise ValueError(f"expected a printed real number, got {x}")
    return float(x)


def _floats(m) -> tuple[float, ...]:
    return tuple(_float(x) for x in m)


def _number(excerpt_id: str, name: str | None = None) -> float:
    if name is not None:
        _lhs_is(excerpt_id, name)
    return _float(excerpt_value(excerpt_id))


def _vector(excerpt_id: str, symbols=None) -> sp.Matrix:
    v = excerpt_value(excerpt_id, symbols)
    if not isinstance(v, sp.MatrixBase) or v.cols != 1:
        raise ValueError(f"excerpt {excerpt_id!r} is not a printed column vector: {v}")
    return v


def _array(excerpt_id: str) -> np.ndarray:
    return np.array(_floats(_vector(excerpt_id)))


def _interval(excerpt_id: str) -> tuple[float, float]:
    v = excerpt_value(excerpt_id)
    if not isinstance(v, sp.MatrixBase) or v.shape != (1, 2):
        raise ValueError(f"excerpt {excerpt_id!r} is not a printed pair: {v}")
    return _floats(v)  # type: ignore[return-value]


def _affine_law(excerpt_id: str, name: str) -> tuple[float, float]:
    """``a + b i`` of a printed per-agent law → ``(a, b)``."""
    _lhs_is(excerpt_id, name)
    e = excerpt_value(excerpt_id, _TIME_AGENT)
    p = sp.Poly(e, _i)
    if p.degree() != 1:
        raise ValueError(f"excerpt {excerpt_id!r} is not affine in i: {e}")
    return _float(p.coeff_monomial(1)), _float(p.coeff_monomial(_i))


def _scaled_diag_kron(excerpt_id: str, name: str, N: int) -> tuple[float, tuple[float, ...]]:
    """``s(\\text{diag}(d_1, ..., d_n) ⊗ I_N)`` → ``(s, (d_1, ..., d_n))`` read off the tree."""
    _lhs_is(excerpt_id, name)
    tree = parse_tree(EXCERPTS[excerpt_id].side_text())
    ok = (
        tree.op == "mul"
        and len(tree.args) == 2
        and tree.args[0].op == "num"
        and tree.args[1].op == "kron"
        and tree.args[1].args[0].op == "diag"
        and all(d.op == "num" for d in tree.args[1].args[0].args)
        and tree.args[1].args[1].op == "eye"
    )
    if not ok:
        raise ValueError(f"excerpt {excerpt_id!r} is not 's(diag(...) ⊗ I_N)': {tree!r}")
    if tree.args[1].args[1].args[0] != N:
        raise ValueError(f"excerpt {excerpt_id!r}: I_{tree.args[1].args[1].args[0]}, N = {N}")
    scale = _float(evaluate(tree.args[0]))
    return scale, tuple(_float(evaluate(d)) for d in tree.args[1].args[0].args)


def _scaled_identity(excerpt_id: str, name: str, size: int) -> float:
    """``s I_n`` → ``s`` (checking ``n == size``)."""
    _lhs_is(excerpt_id, name)
    m = excerpt_value(excerpt_id)
    if not isinstance(m, sp.MatrixBase) or m.shape != (size, size) or m != m[0, 0] * sp.eye(size):
        raise ValueError(f"excerpt {excerpt_id!r} is not a multiple of I_{size}")
    return _float(m[0, 0])


def _sinusoid(e: sp.Expr, per_agent: bool) -> dict:
    """``offset + amp f(freq t + phase i)`` with ``f`` in sin/cos → its parts (exactly)."""
    terms = sp.Add.make_args(sp.expand(e))
    trig = [x for x in terms if x.has(sp.sin, sp.cos)]
    if len(trig) != 1:
        raise ValueError(f"expected one sine or cosine term in {e}")
    (f,) = trig[0].atoms(sp.sin, sp.cos)
    amp = sp.simplify(trig[0] / f)
    offset = sp.expand(e - trig[0])
    arg = sp.expand(f.args[0])
    freq = arg.coeff(_t)
    phase = arg.coeff(_i) if per_agent else sp.S.Zero
    if (
        not amp.is_number
        or not offset.is_number
        or not freq.is_number
        or not phase.is_number
        or sp.expand(arg - freq * _t - phase * _i) != 0
    ):
        raise ValueError(f"{e} is not offset + amp f(freq t + phase i)")
    return {
        "amp": _float(amp),
        "freq": _float(freq),
        "offset": _float(offset),
        "phase": _float(phase),
        "kind": f.func.__name__,
    }


def _leader(excerpt_id: str) -> dict:
    # "q_0(t)" (parsed as the juxtaposition q_0 t) names the leader
    if symbol_names(EXCERPTS[excerpt_id].side_text(0)) != {"q_{0}", "t"}:
        raise ValueError(f"excerpt {excerpt_id!r} does not define q_0(t)")
    parts = [_sinusoid(x, per_agent=False) for x in _vector(excerpt_id, _TIME)]
    return {
        "amp": tuple(p["amp"] for p in parts),
        "freq": tuple(p["freq"] for p in parts),
        "offset": tuple(p["offset"] for p in parts),
        "kind": tuple(p["kind"] for p in parts),
    }


def _disturbance(excerpt_id: str) -> dict:
    _lhs_is(excerpt_id, "f_{i}")
    tree = parse_tree(EXCERPTS[excerpt_id].side_text())
    if not (tree.op == "mul" and len(tree.args) == 2 and tree.args[0].op == "num"):
        raise ValueError(f"excerpt {excerpt_id!r} is not 'scale [...]^T': {tree!r}")
    vec = evaluate(tree.args[1], _TIME_AGENT)
    parts = [_sinusoid(x, per_agent=True) for x in vec]
    if any(p["offset"] != 0 for p in parts):
        raise ValueError(f"excerpt {excerpt_id!r}: the disturbance has an offset")
    return {
        "scale": _float(evaluate(tree.args[0])),
        "amp": tuple(p["amp"] for p in parts),
        "freq": tuple(p["freq"] for p in parts),
        "phase_per_agent": tuple(p["phase"] for p in parts),
        "kind": tuple(p["kind"] for p in parts),
    }


def _defining(name: str, section: str) -> str:
    """Id of the one excerpt of ``section`` whose left side is the symbol ``name``."""
    ids = [
        e.id
        for e in EXCERPTS.values()
        if e.section == section
        and e.side is not None
        and len(split_relations(_strip_unit(e.text, e.unit))[0]) > 1
        and parse(e.side_text(0)) == sp.Symbol(name)
    ]
    if len(ids) != 1:
        raise ValueError(f"{len(ids)} excerpts of {section} define {name}: {ids}")
    return ids[0]


def _printed_P() -> np.ndarray:
    """``P = [P_1, ..., P_4]`` with each column from the excerpt that defines it."""
    _lhs_is("ex1-p", "P")
    names = symbol_names(EXCERPTS["ex1-p"].side_text())
    cols = {name: _vector(_defining(name, _E1)) for name in names}
    return np.array(excerpt_value("ex1-p", cols).tolist(), dtype=float)


#: Sect. 4, Example 1 (and "the same as Example 1" in Example 2): printed H = L + B
#: (excerpt ``ex1-h``).
H_PRINTED = np.array(excerpt_value("ex1-h").tolist(), dtype=float)
_N = H_PRINTED.shape[0]
_G = _number("ex1-g", "g")
_D = len(PRINTED_THETA)  # number of grouped parameters per agent


def _example1() -> dict:
    leader = _leader("ex1-leader")
    n = len(leader["amp"])
    x0 = _array("ex1-x0")
    size = _N * n * len(("q", "dq", "fhat"))
    if x0.size != size:
        raise ValueError(f"ex1-x0 has {x0.size} values, expected N (q, q̇, f̂) = {size}")
    return {
        "N": _N,
        "n": n,
        "g": _G,
        "mass_law": (_affine_law("ex1-m1", "m_{i1}"), _affine_law("ex1-m2", "m_{i2}")),
        "length_law": (_affine_law("ex1-l1", "l_{i1}"), _affine_law("ex1-l2", "l_{i2}")),
        "gamma": _number("ex1-gamma", r"\gamma"),
        # s (diag(a, b) ⊗ I4) → (s, (a, b)); how ⊗ I4 is read is the checks' business
        # (paper_repro.checks.graphs_lmi.LAYOUTS, paper_repro.examples.GAIN_READING_STACKING)
        "K1": _scaled_diag_kron("ex1-k1", "K_{1}", _N),
        "K2": _scaled_diag_kron("ex1-k2", "K_{2}", _N),
        "beta": _scaled_diag_kron("ex1-beta", r"\beta", _N),
        # printed P = [P1, P2, P3, P4] (columns; symmetric as printed)
        "P": _printed_P(),
        "lambda_min_Phi": _number("ex1-lambda-min-phi"),  # printed λ1(Φ)
        "leader": leader,
        "disturbance": _disturbance("ex1-disturbance"),
        # [q_i(0), dq_i(0), fhat_i(0)] for i = 1..4, printed order
        "x0": x0,
        "x0_interval": _interval("ex1-x0-interval"),  # printed "in (-2.01, 1.9)"
    }


def _example2() -> dict:
    leader = _leader("ex2-leader")
    n = len(leader["amp"])
    x0 = _array("ex2-x0")
    size = _N * (n * len(("q", "dq")) + _D)
    if x0.size != size:
        raise ValueError(f"ex2-x0 has {x0.size} values, expected N (q, q̇, Θ̂) = {size}")
    return {
        "N": _N,
        "n": n,
        "g": _G,  # not printed for Example 2: see UNSPECIFIED["g_example2"]
        "mass_law": (_affine_law("ex2-m1", "m_{i1}"), _affine_law("ex2-m2", "m_{i2}")),
        "length_law": (_affine_law("ex2-l1", "l_{i1}"), _affine_law("ex2-l2", "l_{i2}")),
        "P_scale": _scaled_identity("ex2-p", "P", _N),  # P = 0.23 I4
        "epsilon": _number("ex2-epsilon", r"\varepsilon"),
        "Gamma_scale": _scaled_identity("ex2-gamma", r"\Gamma", _N * _D),  # Γ = 8.5 I20
        "c1": _number("ex2-c1", "c_{1}"),
        "c2": _number("ex2-c2", "c_{2}"),
        "c1_threshold": _number("ex2-c1-threshold"),  # printed λN(P²)/(ε λ1(Q))
        "c2_threshold": _number("ex2-c2-threshold"),  # printed ε/2
        "leader": leader,
        # [q_i(0), dq_i(0), Θhat_i(0)] for i = 1..4, printed order (2 + 2 + 5 per agent)
        "x0": x0,
        # printed "in (0.1, 1.5)" -- most printed values lie outside it
        "x0_interval": _interval("ex2-x0-interval"),
    }


#: Example 1 (Sect. 4): disturbance-rejecting law (3), Figs. 2-4.
EXAMPLE1 = maybe_perturbed(_example1())

#: Example 2 (Sect. 4): parameter-adaptive law (14)-(15), Figs. 6-8.
EXAMPLE2 = maybe_perturbed(_example2())

#: Fig. 8 caption (excerpts ``fig8-full``, ``fig8-late``): phase portraits over the full
#: window; purple circles over the late one.
FIG8_WINDOWS = {"full": _interval("fig8-full"), "late": _interval("fig8-late")}

#: What the paper leaves unspecified; each choice is documented and its influence is
#: measured by the check that uses it.
UNSPECIFIED = {
    "K3": "Example 1 gives no K3; Theorem 1's Φ does not contain K3.",
    "horizon": "Figs. 2-4 and 6-7 print no time axis range in the text.",
    "sampling": "The paper does not say how the discontinuous laws were integrated.",
    "g_example2": "Example 2 prints no g; Example 1's printed g (excerpt ex1-g) is used.",
}


def example_arm_parameters(example: dict) -> list[dict[str, float]]:
    """Physical parameters of each agent of an example, under the paper's assumptions.

    The masses and lengths follow the example's printed laws ``a + b i``; ``lc`` and
    ``J`` follow the printed :data:`PRINTED_ASSUMPTIONS` (Sect. 4, Example 1:
    ``l_c = l / 2``, ``J = m l_c² / 3``).  Arithmetic is exact on the printed decimals
    (each law coefficient read back from its shortest float repr, which is the
    printed decimal), rounded to float once.

    Parameters
    ----------
    example : dict
        :data:`EXAMPLE1` or :data:`EXAMPLE2` (keys ``N``, ``g``, ``mass_law``,
        ``length_law``).

    Returns
    -------
    list of dict
        One dictionary per agent ``i = 1..N`` with keys ``m1, m2, l1, l2, lc1, lc2,
        J1, J2, g``.
    """
    for key in ("N", "g", "mass_law", "length_law"):
        if key not in example:
            raise ValueError(f"example lacks the key {key!r}")
    lc = {k: sp.sympify(v) for k, v in PRINTED_ASSUMPTIONS.items() if k.startswith("lc")}
    J = {k: sp.sympify(v) for k, v in PRINTED_ASSUMPTIONS.items() if k.startswith("J")}
    exact = lambda x: sp.Rational(repr(float(x)))  # noqa: E731
    out = []
    for i in range(1, example["N"] + 1):
        vals: dict[sp.Symbol, sp.Rational] = {}
        for k, ((ma, mb), (la, lb)) in enumerate(
            zip(example["mass_law"], example["length_law"], strict=True), start=1
        ):
            vals[sp.Symbol(f"m{k}")] = exact(ma) + exact(mb) * i
            vals[sp.Symbol(f"l{k}")] = exact(la) + exact(lb) * i
        for name, e in lc.items():
            vals[sp.Symbol(name)] = e.subs(vals)
        for name, e in J.items():
            vals[sp.Symbol(name)] = e.subs(vals)
        d = {"g": float(example["g"])}
        d.update({str(s): float(v) for s, v in vals.items()})
        out.append(d)
    return out
