"""Symbolic Euler–Lagrange dynamics of planar serial manipulators, derived from the Lagrangian.

For an ``n``-link planar arm with revolute joints (angles ``q_k`` relative to the
previous link, ``q_1`` from the horizontal, gravity ``g`` in the plane acting in
``-y``) this module

* builds the kinetic energy ``T = ½ Σ_k (m_k |v_ck|² + J_k ω_k²)`` and the
  potential energy ``V = Σ_k m_k g y_ck`` from the link kinematics,
* takes ``M = ∂²T/∂q̇²``, ``C`` from the Christoffel symbols of the first kind
  and ``G = ∂V/∂q`` — the form of eq. (1) of the paper,
* finds grouped (base) parameters ``Θ`` and the regressor ``Y`` with
  ``M ξ̇ + C ξ + G = Y Θ`` for free ``ξ, ξ̇`` (Property 3),
* turns everything into vectorised numpy callables (:class:`NumericArm`).

Nothing of ``M``, ``C``, ``G``, ``Y`` or ``Θ`` is typed in; for ``n = 2`` the
grouping found here coincides with the paper's Θ₁…Θ₅ of Example 1 (checked in
the tests and the claims ledger).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import sympy as sp

__all__ = [
    "ArmParameters",
    "NumericArm",
    "PlanarArm",
    "Regressor",
    "christoffel_C",
]


# ----------------------------------------------------------------------------- parameters


def _as_float_tuple(name: str, values: object, n: int | None) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in np.atleast_1d(np.asarray(values, dtype=float)))
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"parameter {name!r} must be a sequence of numbers, got {values!r}"
        ) from exc
    if n is not None and len(out) != n:
        raise ValueError(f"parameter {name!r} has {len(out)} entries, expected {n} (one per link)")
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"parameter {name!r} has non-finite entries: {out}")
    return out


@dataclass(frozen=True)
class ArmParameters:
    """Physical parameters of one planar arm.

    Parameters
    ----------
    m : sequence of float
        Link masses ``m1..mn`` (> 0).
    l : sequence of float
        Link lengths ``l1..ln`` (> 0).
    lc : sequence of float
        Distance of each link's centre of mass from its joint, ``0 <= lc_k <= l_k``.
    J : sequence of float
        Moment of inertia of each link about its centre of mass (>= 0).
    g : float
        Gravitational acceleration (>= 0), 9.8 m/s² in the paper.
    """

    m: tuple[float, ...]
    l: tuple[float, ...]
    lc: tuple[float, ...]
    J: tuple[float, ...]
    g: float = 9.8

    def __post_init__(self) -> None:
        m = _as_float_tuple("m", self.m, None)
        n = len(m)
        if n < 1:
            raise ValueError("parameter 'm' is empty: an arm has at least one link")
        fields = {"m": m}
        for name in ("l", "lc", "J"):
            fields[name] = _as_float_tuple(name, getattr(self, name), n)
        for name, vals in fields.items():
            object.__setattr__(self, name, vals)
        for k in range(n):
            if fields["m"][k] <= 0:
                raise ValueError(f"parameter 'm{k + 1}' must be positive, got {fields['m'][k]}")
            if fields["l"][k] <= 0:
                raise ValueError(f"parameter 'l{k + 1}' must be positive, got {fields['l'][k]}")
            if not 0 <= fields["lc"][k] <= fields["l"][k]:
                raise ValueError(
                    f"parameter 'lc{k + 1}' = {fields['lc'][k]} puts the centre of mass outside "
                    f"link {k + 1} (need 0 <= lc{k + 1} <= l{k + 1} = {fields['l'][k]})"
                )
            if fields["J"][k] < 0:
                raise ValueError(f"parameter 'J{k + 1}' must be non-negative, got {fields['J'][k]}")
        g = float(self.g)
        if not math.isfinite(g) or g < 0:
            raise ValueError(f"parameter 'g' must be finite and non-negative, got {self.g}")
        object.__setattr__(self, "g", g)

    @property
    def n(self) -> int:
        """Number of links."""
        return len(self.m)

    @classmethod
    def uniform_rods(cls, m: Sequence[float], l: Sequence[float], g: float = 9.8) -> ArmParameters:
        """Uniform slender links: ``lc = l/2`` and ``J = m lc²/3`` (= m l²/12), as in Example 1."""
        m = _as_float_tuple("m", m, None)
        l = _as_float_tuple("l", l, len(m))
        lc = tuple(x / 2 for x in l)
        J = tuple(mk * ck**2 / 3 for mk, ck in zip(m, lc, strict=True))
        return cls(m=m, l=l, lc=lc, J=J, g=g)

    @classmethod
    def from_dict(cls, d: Mapping[str, float]) -> ArmParameters:
        """Build from ``{"m1":.., "l1":.., "lc1":.., "J1":.., ..., "g":..}``."""
        n = sum(1 for k in d if k.startswith("m") and k[1:].isdigit())
        if n == 0:
            raise ValueError("parameter dictionary has no masses 'm1', 'm2', ...")
        vals = {}
        for name in ("m", "l", "lc", "J"):
            keys = [f"{name}{k}" for k in range(1, n + 1)]
            missing = [k for k in keys if k not in d]
            if missing:
                raise ValueError(f"parameter dictionary is missing {missing}")
            vals[name] = tuple(d[k] for k in keys)
        return cls(**vals, g=d.get("g", 9.8))

    def as_dict(self) -> dict[str, float]:
        """``{"m1":.., ..., "g":..}``, the names of :attr:`PlanarArm.parameters`."""
        out = {}
        for name in ("m", "l", "lc", "J"):
            for k, v in enumerate(getattr(self, name), start=1):
                out[f"{name}{k}"] = v
        out["g"] = self.g
        return out


# ----------------------------------------------------------------------------- symbolic


def christoffel_C(M: sp.Matrix, q: Sequence[sp.Symbol], dq: Sequence[sp.Symbol]) -> sp.Matrix:
    """Coriolis/centripetal matrix from the Christoffel symbols of the first kind.

    ``C_kj = Σ_i c_ijk q̇_i`` with ``c_ijk = ½(∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)``;
    this is the factorisation for which ``Ṁ − 2C`` is skew-symmetric (Property 2).

    Parameters
    ----------
    M : sympy Matrix, shape (n, n)
        Symmetric inertia matrix in the joint angles ``q``.
    q : sequence of Symbol
        Joint angles ``q_1..q_n``.
    dq : sequence of Symbol
        Joint velocities ``q̇_1..q̇_n``.

    Returns
    -------
    sympy Matrix, shape (n, n)
        ``C(q, q̇)`` of eq. (1), each entry expanded.
    """
    n = len(q)
    dM = [M.diff(qi) for qi in q]
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sp.expand(
                sum(
                    sp.Rational(1, 2) * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * dq[i]
                    for i in range(n)
                )
            )
    return C


def _trig_atoms(expr: sp.Expr) -> list[sp.Expr]:
    return sorted(expr.atoms(sp.sin, sp.cos), key=sp.default_sort_key)


def _terms(expr: sp.Expr, signal_symbols: Sequence[sp.Symbol]) -> list[tuple[sp.Expr, sp.Expr]]:
    """Split ``expr`` into (signal monomial, parameter coefficient) pairs.

    The signal monomials are products of sin/cos atoms and ``signal_symbols``;
    the order is deterministic (constant term first, then sympy's sort order).
    """
    expr = sp.expand(expr)
    if expr == 0:
        return []
    gens = [*_trig_atoms(expr), *signal_symbols]
    if not gens:
        return [(sp.Integer(1), expr)]
    poly = sp.Poly(expr, *gens)
    out = []
    for monom, coeff in sorted(poly.terms(), key=lambda mc: (sum(mc[0]), mc[0][::-1])):
        signal = sp.Mul(*[g**e for g, e in zip(gens, monom, strict=True)])
        out.append((signal, sp.sympify(coeff)))
    return out


@dataclass(frozen=True)
class Regressor:
    """The linear parametrisation of Property 3.

    Attributes
    ----------
    Y : sympy.Matrix
        ``n × d`` regressor in ``q, q̇, ξ, ξ̇`` and ``g``.
    theta : sympy.Matrix
        ``d × 1`` grouped parameters in the physical symbols (``Θ`` of the paper).
    theta_symbols : tuple of Symbol
        Symbols ``Θ_1..Θ_d`` standing for ``theta``.
    xi, dxi : tuple of Symbol
        The free vectors ``ξ`` and ``ξ̇``.
    M_theta, C_theta, G_theta : sympy.Matrix
        ``M``, ``C`` (with ``q̇``) and ``G`` written linearly in ``theta_symbols``.
    """

    Y: sp.Matrix
    theta: sp.Matrix
    theta_symbols: tuple[sp.Symbol, ...]
    xi: tuple[sp.Symbol, ...]
    dxi: tuple[sp.Symbol, ...]
    M_theta: sp.Matrix
    C_theta: sp.Matrix
    G_theta: sp.Matrix

    @property
    def d(self) -> int:
        """Number of grouped parameters."""
        return len(self.theta_symbols)


@dataclass(frozen=True, eq=False)
class PlanarArm:
    """Symbolic dynamics of an ``n``-link planar revolute arm (eq. (1) of the paper).

    Build with :func:`lagproof.models.planar_arm`.  ``M``, ``C``, ``G`` are sympy
    matrices in :attr:`q`, :attr:`dq` and the symbols of :attr:`parameters`.

    Parameters
    ----------
    n : int
        Number of links (``n >= 1``).

    Attributes
    ----------
    q, dq : tuple of Symbol
        Joint angles ``q1..qn`` and velocities ``dq1..dqn`` (real symbols).
    parameters : dict of str to Symbol
        Physical parameters ``m_k``, ``l_k``, ``lc_k``, ``J_k`` (mass, length,
        centre-of-mass distance, inertia of link ``k``) and gravity ``g``, positive.

    Raises
    ------
    ValueError
        If ``n`` is not a positive integer.
    """

    n: int
    q: tuple[sp.Symbol, ...] = field(init=False)
    dq: tuple[sp.Symbol, ...] = field(init=False)
    parameters: dict[str, sp.Symbol] = field(init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.n, int | np.integer) or self.n < 1:
            raise ValueError(f"number of links n must be a positive integer, got {self.n!r}")
        n = int(self.n)
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "q", sp.symbols(f"q1:{n + 1}", real=True))
        object.__setattr__(self, "dq", sp.symbols(f"dq1:{n + 1}", real=True))
        params: dict[str, sp.Symbol] = {}
        for name in ("m", "l", "lc", "J"):
            for k in range(1, n + 1):
                params[f"{name}{k}"] = sp.Symbol(f"{name}{k}", positive=True)
        params["g"] = sp.Symbol("g", positive=True)
        object.__setattr__(self, "parameters", params)

    # -- kinematics and energies ---------------------------------------------------------
    def _p(self, name: str) -> list[sp.Symbol]:
        return [self.parameters[f"{name}{k}"] for k in range(1, self.n + 1)]

    @cached_property
    def absolute_angles(self) -> tuple[sp.Expr, ...]:
        """Link angles from the horizontal, ``θ_k = q_1 + … + q_k``."""
        return tuple(sum(self.q[: k + 1]) for k in range(self.n))

    @cached_property
    def com_positions(self) -> tuple[sp.Matrix, ...]:
        """Planar positions of the links' centres of mass."""
        l, lc, th = self._p("l"), self._p("lc"), self.absolute_angles
        out = []
        for k in range(self.n):
            base = sum(
                (sp.Matrix([l[j] * sp.cos(th[j]), l[j] * sp.sin(th[j])]) for j in range(k)),
                sp.zeros(2, 1),
            )
            out.append(base + sp.Matrix([lc[k] * sp.cos(th[k]), lc[k] * sp.sin(th[k])]))
        return tuple(out)

    @cached_property
    def kinetic_energy(self) -> sp.Expr:
        """``T = ½ Σ (m_k |v_ck|² + J_k ω_k²)`` with ``v_ck = (∂p_ck/∂q) q̇``."""
        m, J = self._p("m"), self._p("J")
        dq = sp.Matrix(self.dq)
        T = sp.Integer(0)
        for k, p in enumerate(self.com_positions):
            v = p.jacobian(self.q) * dq
            omega = sum(self.dq[: k + 1])
            T += sp.Rational(1, 2) * (m[k] * (v.T * v)[0, 0] + J[k] * omega**2)
        return T

    @cached_property
    def potential_energy(self) -> sp.Expr:
        """``V = g Σ m_k y_ck`` (gravity along ``-y``)."""
        m, g = self._p("m"), self.parameters["g"]
        return sp.expand(g * sum(mk * p[1] for mk, p in zip(m, self.com_positions, strict=True)))

    @cached_property
    def lagrangian(self) -> sp.Expr:
        """``L = T − V``."""
        return self.kinetic_energy - self.potential_energy

    # -- M, C, G ---------------------------------------------------------------------------
    @cached_property
    def M_raw(self) -> sp.Matrix:
        """``∂²T/∂q̇²`` exactly as differentiated (before trigonometric simplification)."""
        return sp.hessian(self.kinetic_energy, self.dq)

    @cached_property
    def M(self) -> sp.Matrix:
        """Inertia matrix ``M(q)``: :attr:`M_raw` with products of sin/cos combined.

        ``fu.TR10i`` rewrites ``cos a cos b + sin a sin b`` as ``cos(a − b)`` and
        ``sin² x`` is replaced by ``1 − cos² x``; that this is the same matrix is
        proven in the tests (``trig_is_zero``).
        """
        from sympy.simplify.fu import TR10i

        def pythagoras(e: sp.Expr) -> sp.Expr:
            return e.replace(
                lambda x: x.is_Pow and x.exp == 2 and isinstance(x.base, sp.sin),
                lambda x: 1 - sp.cos(x.base.args[0]) ** 2,
            )

        n = self.n
        M = sp.zeros(n, n)
        for i in range(n):
            for j in range(i, n):
                e = sp.expand(pythagoras(sp.expand(TR10i(sp.expand(self.M_raw[i, j])))))
                M[i, j] = M[j, i] = e
        return M

    @cached_property
    def C(self) -> sp.Matrix:
        """Coriolis/centripetal matrix ``C(q, q̇)`` (Christoffel symbols of the first kind)."""
        return christoffel_C(self.M, self.q, self.dq)

    @cached_property
    def G(self) -> sp.Matrix:
        """Gravity vector ``G(q) = ∂V/∂q``."""
        return sp.Matrix([sp.expand(self.potential_energy.diff(qk)) for qk in self.q])

    def euler_lagrange(self, ddq: Sequence[sp.Symbol]) -> sp.Matrix:
        """``d/dt ∂L/∂q̇ − ∂L/∂q`` with ``q̈ = ddq`` (the left side of eq. (1))."""
        L = self.lagrangian
        out = []
        for k in range(self.n):
            p = L.diff(self.dq[k])
            dp = sum(p.diff(qi) * dqi for qi, dqi in zip(self.q, self.dq, strict=True)) + sum(
                p.diff(dqi) * ddqi for dqi, ddqi in zip(self.dq, ddq, strict=True)
            )
            out.append(dp - L.diff(self.q[k]))
        return sp.Matrix(out)

    # -- regressor -------------------------------------------------------------------------
    def regressor(self) -> Regressor:
        """Grouped parameters ``Θ`` and regressor ``Y`` with ``Mξ̇ + Cξ + G = YΘ`` (Property 3).

        The grouping is found, not typed: every coefficient of a sin/cos monomial
        in the entries of ``M`` (upper triangle, row by row) and in ``V/g`` is a
        polynomial in the physical parameters; a basis of their span is picked
        greedily in that order (each element made primitive with a positive
        leading coefficient).  ``M`` and ``V`` are then rewritten linearly in
        the basis, ``C`` follows from the Christoffel symbols of that ``M`` and
        ``Y`` is the Jacobian of ``M ξ̇ + C ξ + G`` with respect to ``Θ``.
        ``g`` stays in ``Y`` as in the paper.
        """
        return self._regressor

    @cached_property
    def _regressor(self) -> Regressor:
        n = self.n
        g = self.parameters["g"]
        phys = [s for name, s in self.parameters.items() if name != "g"]
        sources: list[tuple[tuple, sp.Expr]] = []  # (where, expression)
        for i in range(n):
            for j in range(i, n):
                sources.append((("M", i, j), self.M[i, j]))
        sources.append((("V",), sp.expand(self.potential_energy / g)))

        basis: list[sp.Poly] = []

        def coords(poly: sp.Poly) -> dict[tuple, sp.Rational]:
            return dict(poly.terms())

        def independent(candidate: sp.Poly) -> bool:
            keys = sorted({m for b in [*basis, candidate] for m in coords(b)})
            mat = sp.Matrix([[coords(b).get(k, 0) for k in keys] for b in [*basis, candidate]])
            return mat.rank() == len(basis) + 1

        split: list[tuple[tuple, list[tuple[sp.Expr, sp.Poly]]]] = []
        for where, expr in sources:
            terms = []
            for signal, coeff in _terms(expr, []):
                poly = sp.Poly(coeff, *phys)
                terms.append((signal, poly))
                _, prim = poly.primitive()
                if prim.LC() < 0:
                    prim = -prim
                if not basis or independent(prim):
                    basis.append(prim)
            split.append((where, terms))
        d = len(basis)
        th = sp.symbols(f"Theta1:{d + 1}", real=True)
        keys = sorted({m for b in basis for m in coords(b)})
        B = sp.Matrix([[coords(b).get(k, 0) for k in keys] for b in basis]).T  # keys × d

        def in_basis(poly: sp.Poly) -> sp.Expr:
            c = coords(poly)
            extra = set(c) - set(keys)
            if extra:  # cannot happen: every coefficient was offered to the basis
                raise AssertionError(f"coefficient outside the span: {poly}")
            rhs = sp.Matrix([c.get(k, 0) for k in keys])
            sol, params = B.gauss_jordan_solve(rhs)
            if params.shape[0]:
                raise AssertionError("grouped parameters are not independent")
            return sum(sol[i] * th[i] for i in range(d))

        M_th = sp.zeros(n, n)
        V_th = sp.Integer(0)
        for where, terms in split:
            e = sum((signal * in_basis(poly) for signal, poly in terms), sp.Integer(0))
            if where[0] == "M":
                M_th[where[1], where[2]] = M_th[where[2], where[1]] = sp.expand(e)
            else:
                V_th = sp.expand(g * e)
        C_th = christoffel_C(M_th, self.q, self.dq)
        G_th = sp.Matrix([V_th.diff(qk) for qk in self.q])
        xi = sp.symbols(f"xi1:{n + 1}", real=True)
        dxi = sp.symbols(f"dxi1:{n + 1}", real=True)
        tau = M_th * sp.Matrix(dxi) + C_th * sp.Matrix(xi) + G_th
        Y = tau.jacobian(th).applyfunc(sp.expand)
        theta = sp.Matrix([b.as_expr() for b in basis])
        return Regressor(
            Y=Y,
            theta=theta,
            theta_symbols=tuple(th),
            xi=tuple(xi),
            dxi=tuple(dxi),
            M_theta=M_th,
            C_theta=C_th,
            G_theta=G_th,
        )

    # -- numerics --------------------------------------------------------------------------
    def numeric(self, params: ArmParameters | Sequence[ArmParameters]) -> NumericArm:
        """Fast vectorised numpy callables for ``M``, ``C``, ``G``, ``Y``.

        Parameters
        ----------
        params : ArmParameters or sequence of ArmParameters
            One parameter set, or one per agent (nonidentical agents).
        """
        return NumericArm(self, params)

    @cached_property
    def _lambdified(self) -> dict[str, Callable]:
        reg = self.regressor()
        g = self.parameters["g"]
        th = reg.theta_symbols
        args = {
            "M": (*self.q, *th),
            "C": (*self.q, *self.dq, *th),
            "G": (*self.q, *th, g),
            "Y": (*self.q, *self.dq, *reg.xi, *reg.dxi, g),
        }
        exprs = {"M": reg.M_theta, "C": reg.C_theta, "G": reg.G_theta, "Y": reg.Y}
        out = {}
        for key, mat in exprs.items():
            flat = list(mat)
            out[key] = sp.lambdify(args[key], flat, modules="numpy", cse=True)
        theta_fn = sp.lambdify(
            [s for name, s in self.parameters.items() if name != "g"], list(reg.theta), "numpy"
        )
        out["theta"] = theta_fn
        return out


def _stack(entries: list, shape: tuple[int, ...], batch: tuple[int, ...]) -> np.ndarray:
    arrs = np.broadcast_arrays(*[np.asarray(e, dtype=float) for e in entries])
    out = np.stack([np.broadcast_to(a, batch) for a in arrs], axis=-1)
    return out.reshape((*batch, *shape))


class NumericArm:
    """Vectorised numeric dynamics of one arm type for ``K`` agents with their own parameters.

    Every method accepts arrays whose last axis has length ``n``; leading axes
    broadcast against the agent axis (length ``K``, or none for one parameter set).

    Parameters
    ----------
    arm : PlanarArm
        The symbolic arm whose lambdified ``M``, ``C``, ``G`` are evaluated.
    params : ArmParameters or sequence of ArmParameters
        One parameter set (no agent axis) or one per agent (agent axis of length
        ``K``), each with ``arm.n`` links.

    Attributes
    ----------
    theta : ndarray, shape (K, d) or (d,)
        Grouped parameters of each agent.
    g : ndarray, shape (K,) or ()
        Gravity of each agent.

    Raises
    ------
    ValueError
        If ``params`` is empty, holds something other than :class:`ArmParameters`,
        or a parameter set has a different number of links than ``arm``.
    """

    def __init__(self, arm: PlanarArm, params: ArmParameters | Sequence[ArmParameters]):
        single = isinstance(params, ArmParameters)
        plist = [params] if single else list(params)
        if not plist:
            raise ValueError("params is empty: give at least one ArmParameters")
        for i, p in enumerate(plist):
            if not isinstance(p, ArmParameters):
                raise ValueError(f"params[{i}] is {type(p).__name__}, expected ArmParameters")
            if p.n != arm.n:
                raise ValueError(f"params[{i}] has {p.n} links but the arm has n = {arm.n}")
        self.arm = arm
        self.n = arm.n
        self.params = tuple(plist)
        self._fn = arm._lambdified
        phys = np.array(
            [[v for k, v in p.as_dict().items() if k != "g"] for p in plist], dtype=float
        )
        theta = np.stack(
            [
                np.broadcast_to(np.asarray(t, float), (len(plist),))
                for t in self._fn["theta"](*phys.T)
            ],
            axis=-1,
        )
        g = np.array([p.g for p in plist])
        self.theta = theta[0] if single else theta
        self.g = g[0] if single else g
        self.d = theta.shape[-1]

    @property
    def K(self) -> int:
        """Number of parameter sets (agents)."""
        return len(self.params)

    def _check(self, name: str, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != self.n:
            raise ValueError(
                f"{name} must have last axis of length n = {self.n}, got shape {x.shape}"
            )
        return x

    def _batch(self, *xs: np.ndarray) -> tuple[int, ...]:
        shapes = [x.shape[:-1] for x in xs] + [self.theta.shape[:-1]]
        try:
            return np.broadcast_shapes(*shapes)
        except ValueError as exc:
            raise ValueError(
                f"array shapes {[x.shape for x in xs]} do not broadcast against {self.K} agents"
            ) from exc

    def M(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrices, shape ``(..., n, n)``."""
        q = self._check("q", q)
        b = self._batch(q)
        return _stack(
            self._fn["M"](*np.moveaxis(q, -1, 0), *np.moveaxis(self.theta, -1, 0)),
            (self.n, self.n),
            b,
        )

    def C(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis matrices, shape ``(..., n, n)``."""
        q, dq = self._check("q", q), self._check("dq", dq)
        b = self._batch(q, dq)
        vals = self._fn["C"](
            *np.moveaxis(q, -1, 0), *np.moveaxis(dq, -1, 0), *np.moveaxis(self.theta, -1, 0)
        )
        return _stack(vals, (self.n, self.n), b)

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity vectors, shape ``(..., n)``."""
        q = self._check("q", q)
        b = self._batch(q)
        vals = self._fn["G"](*np.moveaxis(q, -1, 0), *np.moveaxis(self.theta, -1, 0), self.g)
        return _stack(vals, (self.n,), b)

    def Y(self, q: np.ndarray, dq: np.ndarray, xi: np.ndarray, dxi: np.ndarray) -> np.ndarray:
        """Regressors, shape ``(..., n, d)``, with ``Y(q, q̇, ξ, ξ̇) Θ = M ξ̇ + C ξ + G``."""
        q, dq = self._check("q", q), self._check("dq", dq)
        xi, dxi = self._check("xi", xi), self._check("dxi", dxi)
        b = self._batch(q, dq, xi, dxi)
        vals = self._fn["Y"](
            *np.moveaxis(q, -1, 0),
            *np.moveaxis(dq, -1, 0),
            *np.moveaxis(xi, -1, 0),
            *np.moveaxis(dxi, -1, 0),
            self.g,
        )
        return _stack(vals, (self.n, self.d), b)

    def forward(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations ``q̈ = M⁻¹(τ − C q̇ − G)`` of eq. (1), shape ``(..., n)``."""
        M = self.M(q)
        rhs = np.asarray(tau, float) - np.einsum("...ij,...j->...i", self.C(q, dq), dq) - self.G(q)
        return np.linalg.solve(M, rhs[..., None])[..., 0]
