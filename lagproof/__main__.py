"""Command line: certify Theorem 1's LMI for your own network.

``python -m lagproof certify SCENARIO.toml [--out CERT.json] [--feasibility]``
    Read a network, gains and options from TOML, maximise the LMI margin (lagproof's
    structured barrier by default; Clarabel for the normalisations it does not do), round
    P to rationals and prove Φ(P) ≻ 0, P ≻ 0 (and the Lyapunov matrix ≻ 0) exactly.
    Exit 0 after writing the certificate; exit 1 with the refutation or the solver status
    otherwise; exit 2 on invalid input.
    With ``--feasibility`` (or ``goal = "feasibility"`` in ``[lmi]``) no margin is
    optimised: the fast route :func:`lagproof.certify.certify_feasible` (Riccati
    candidates, then a phase-I barrier) looks for any P that the exact certifier
    accepts -- seconds instead of minutes for large N.
``python -m lagproof certify --check CERT.json [--scenario SCENARIO.toml]``
    Re-verify a stored certificate in exact arithmetic (no solver).  With
    ``--scenario`` (use it in CI) the certificate's stored problem -- H, gains, N, n,
    the Φ form and which Lyapunov condition -- must equal the scenario's exactly;
    otherwise any self-consistent certificate of some other problem would pass.
    A certificate without a Lyapunov condition reports "Q not required"; if the
    scenario requires one, the problems differ and the check fails.  Everything is
    verified: the problem first (fail fast), the scenario's ``[lmi].P`` if it has one,
    the stored claim text, H = L + B exactly, then Φ on the joint blocks (as certify),
    P and Q.  Unknown fields and JSON floats are bad input (exit 2).
    A certificate records where it came from (``about``: the scenario's name and file
    as given, the route -- margin, margin-sdp, feasibility or given-P --, the lagproof
    version and an ISO 8601 UTC time); ``--check`` prints that record first, checks it
    for form only, and decides from the exact data alone (a certificate without the
    record, as written before it existed, is checked as before).
    Without ``--scenario`` only self-consistency can be checked: the output says
    "self-consistency only: not tied to a scenario" and the exit status is 1 (a gate
    that forgot ``--scenario`` fails closed) unless ``--self-consistent-ok`` is given.

Hostile input: numbers are parsed with bounded digits and exponents
(:mod:`lagproof.numbers`), and the memory and time of the route are estimated before
any work (:mod:`lagproof.cost`); an unaffordable problem is exit 2 naming the estimate
and the route that would fit (``--feasibility``).  Limits and overrides
(``LAGPROOF_MEMORY_BYTES``, ``LAGPROOF_MAX_SECONDS``) are documented there.

``python -m lagproof synthesize | montecarlo | simulate | sweep ...``
    Gain synthesis with certificates, robustness Monte Carlo and Dask sweeps: see
    :mod:`lagproof.commands` (same exit codes; the scenario format gains the simulation
    sections of :mod:`lagproof.scenario.simulation`).

Exit status (for CI gates)::

    0  proven (certificate written) / certificate valid for the given --scenario
    1  not proven, refuted, or certificate invalid / of a different problem /
       self-consistent only (--check without --scenario, unless --self-consistent-ok)
    2  bad input: unreadable, malformed or invalid scenario, certificate or arguments
    3  internal error while computing (a bug: please report; never a verdict)

Numbers are exact: scenario TOML floats are read as decimals (``0.1176`` is
1176/10000, ``1e-13`` is 10⁻¹³), gains ``scale * values`` and ``H = L + B`` are built
in rational arithmetic from the weights as written (at most 100 digits, exponents up
to ±400, nonzero magnitudes 1e-30 .. 1e30).

Scenario format (every key is checked; unknown keys are errors)::

    [graph]                 # one of: edges (+ pinned), adjacency (+ pinning), H
    N = 4
    edges = [[2, 3], [4, 2], [1, 4], [3, 4]]   # [sender, receiver(, weight)]; 0 = leader
    pinned = [1, 2]                            # or a table {"1" = 0.5}
    # adjacency = [[...]]  pinning = [...]      (a_ij > 0: agent i receives from j)
    # H = [[...]]

    [gains]
    n = 2
    K1 = {scale = 0.08, values = [1.4, 0.76]}  # per joint (all agents), or N x n lists
    K2 = [0.1176, 0.1032]
    beta = [2.425, 3.0]

    [lmi]                    # optional
    form = "derived"         # or "printed" (Sect. 3.1 as printed)
    lyapunov = "PH"          # "PH" (PH + HᵀP), "HP" (HP + PHᵀ) or "none"
    normalisation = "joint"  # see lagproof.lmi.maximise_margin; "trace"/"unit" use cvxpy
    structured = true        # false: the full 2nN LMI with cvxpy (route "margin-sdp")
    goal = "margin"          # or "feasibility" (fast route, any certified P)
    decimals = 8             # rounding of P before the exact proof
    P = [[...]]              # optional: certify this P instead of solving
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names _LAZY binds at run time
    from lagproof.certify import (
        LDL_MAX_SIZE,
        Certificate,
        CertificateAbout,
        ExactProblem,
        certify,
        certify_feasible,
        check_certificate,
        load_certificate,
        problem_differences,
        save_certificate,
    )
    from lagproof.cost import MARGIN_MAX_ITERATIONS, CostError, entry_bits, require_affordable
    from lagproof.lmi import (
        CENTRAL_SHARE,
        central_margin_point,
        maximise_margin,
        maximise_margin_barrier,
    )
    from lagproof.numbers import parse_exact, read_input, short
    from lagproof.scenario import Scenario, load_scenario
    from lagproof.scenario.exact import GOALS, MARGIN_RTOL, margin_route

__all__ = ["GOALS", "Scenario", "load_scenario", "main", "margin_route"]

#: Names the command bodies use, imported only when a command runs (after argument
#: parsing), so that ``python -m lagproof --help`` loads no numerics.  Module attributes
#: on first access as well (``from lagproof.__main__ import load_scenario``).
_LAZY: dict[str, str] = {
    **dict.fromkeys(
        (
            "Certificate",
            "CertificateAbout",
            "ExactProblem",
            "certify",
            "certify_feasible",
            "check_certificate",
            "load_certificate",
            "problem_differences",
            "save_certificate",
        ),
        "lagproof.certify",
    ),
    "LDL_MAX_SIZE": "lagproof.certify",
    **dict.fromkeys(
        ("CostError", "MARGIN_MAX_ITERATIONS", "entry_bits", "require_affordable"), "lagproof.cost"
    ),
    **dict.fromkeys(
        ("CENTRAL_SHARE", "central_margin_point", "maximise_margin", "maximise_margin_barrier"),
        "lagproof.lmi",
    ),
    **dict.fromkeys(("parse_exact", "read_input", "short"), "lagproof.numbers"),
    **dict.fromkeys(("GOALS", "MARGIN_RTOL", "margin_route"), "lagproof.scenario.exact"),
    **dict.fromkeys(("Scenario", "load_scenario"), "lagproof.scenario"),
}


def _resolve(name: str) -> Any:
    import importlib

    return getattr(importlib.import_module(_LAZY[name]), name)


def _bind() -> None:
    """Bind every lazy name into this module (a name already set, e.g. patched, is kept)."""
    g = globals()
    for name in _LAZY:
        if name not in g:
            g[name] = _resolve(name)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = globals()[name] = _resolve(name)
        return value
    raise AttributeError(f"module 'lagproof.__main__' has no attribute {name!r}")


def _fmt(x: Fraction) -> str:
    return f"{float(x):.6g}"


def _print_refutations(refutations: Sequence[Any]) -> None:
    for r in refutations:
        print(
            f"  refutation of {r.which}: zeta^T M zeta = {r.value} "
            f"(~{float(r.value):.6g}); zeta = [{', '.join(map(str, r.zeta))}]"
        )


def _cmd_certify(
    sc: Scenario, scenario_path: str, out: str | None, feasibility: bool, sampled: bool = True
) -> int:
    prob = sc.problem
    goal = "feasibility" if feasibility else sc.goal
    print(
        f"scenario {sc.name}: N = {prob.N}, n = {prob.n}, Φ {prob.form}, "
        f"Lyapunov {prob.lyapunov or 'none'}, goal {goal}"
    )
    prob_bits = entry_bits(prob.H, prob.K1, prob.K2, prob.beta, *([sc.P] if sc.P else []))
    route = "given-P" if sc.P is not None else goal
    if route == "margin":
        route = margin_route(sc.normalisation, sc.structured)
    est = require_affordable(prob.N, prob.n, route, sc.name, bits=prob_bits)
    print(f"cost estimate ({route} route): {est.describe()}")
    if sc.P is None and goal == "feasibility":
        fres = certify_feasible(prob, decimals=sc.decimals)
        for a in fres.attempts:
            print(f"candidate {a.route}: float margin {a.float_margin:.6g}, {a.message}")
        if not fres.proven:
            print(f"NOT PROVEN: {fres.message}")
            _print_refutations(fres.refutations)
            return 1
        return _write_certificate(fres.certificate, scenario_path, out, sampled, sc.name, route)
    if sc.P is not None:
        P: Any = sc.P
        print("using the P given in [lmi].P")
        decimals = None
    else:
        if route == "margin":  # no cvxpy: the Newton matrix is the one dense object
            res = maximise_margin_barrier(
                prob.H_float(),
                prob.gains(),
                form=prob.form,
                lyapunov=prob.lyapunov,
                rtol=MARGIN_RTOL,
                max_newton=MARGIN_MAX_ITERATIONS,
            )
        else:
            res = maximise_margin(
                prob.H_float(),
                prob.gains(),
                form=prob.form,
                structured=sc.structured,
                normalisation=sc.normalisation,
                lyapunov=prob.lyapunov,
            )
        note = f" (fallback: {res.fallback})" if res.fallback else ""
        print(
            f"solver {res.solver}{note}: status {res.status}, margin t = "
            f"{res.t if res.t is None else f'{res.t:.6g}'}"
        )
        if res.P is None:
            print(f"NOT PROVEN: no candidate P (solver status {res.status})")
            return 1
        if res.t is not None and res.t <= 0:
            print(
                "solver: maximum margin t <= 0, the LMI looks infeasible (float evidence); "
                "the exact refutations below concern the returned P"
            )
        P, decimals = res.P, sc.decimals
        if route == "margin" and res.t is not None and res.t > 0:
            # certify the central point, not the solver's last iterate: the maximum-margin
            # P can be a face, and where on it a solver stops depends on the BLAS kernel
            # (Example 1's moved by 1e-4); the central point is unique, so the
            # certificate is the same on every machine
            cen = central_margin_point(
                prob.H_float(),
                prob.gains(),
                form=prob.form,
                lyapunov=prob.lyapunov,
                max_newton=MARGIN_MAX_ITERATIONS,
            )
            if cen.status == "central":
                P = cen.P
                print(
                    f"certified P: the barrier's central point at mu = {cen.extra['mu']:.2g} "
                    f"(unique; margin t = {cen.t:.6g}, {CENTRAL_SHARE:.0%} of t at most given up)"
                )
    result = certify(prob, P, decimals=decimals)
    if not result.proven:
        # the result's message is a verdict line of its own ("not proven: ..."): say it once
        msg = result.message
        if msg.lower().startswith("not proven: "):
            msg = msg[len("not proven: ") :]
        print(f"NOT PROVEN: {msg}")
        _print_refutations(result.refutations)
        return 1
    return _write_certificate(result.certificate, scenario_path, out, sampled, sc.name, route)


def _target(scenario_path: str, out: str | None) -> Path:
    """Where the certificate goes; never the scenario itself, never an empty name."""
    if out is not None and not out.strip():
        raise ValueError("--out: empty path; give a file name such as cert.json")
    target = Path(out) if out is not None else Path(scenario_path).with_suffix(".cert.json")
    if target.exists() and target.is_dir():
        raise ValueError(f"--out: {target} is a directory; give a file name such as cert.json")
    try:
        same = target.exists() and os.path.samefile(target, scenario_path)
    except OSError:
        same = False
    if same or target.resolve() == Path(scenario_path).resolve():
        raise ValueError(
            f"--out: {target} is the scenario file itself; writing the certificate there "
            "would overwrite the scenario (choose another path)"
        )
    return target


def _scope_note(scenario_path: str, sampled: bool = True) -> None:
    """Say what the certificate does not cover, and run the sampled loop briefly."""
    from lagproof.nominal import CERTIFICATE_SCOPE, sampled_check

    print(CERTIFICATE_SCOPE)
    print(
        sampled_check(scenario_path).message
        if sampled
        else "sampled loop: not checked (--no-sampled-check)"
    )


def _write_certificate(
    cert: Certificate,
    scenario_path: str,
    out: str | None,
    sampled: bool = True,
    scenario: str = "",
    route: str = "margin",
) -> int:
    from dataclasses import replace

    prob = cert.problem
    target = _target(scenario_path, out)
    # where it came from, beside the proof (descriptive: --check prints it, never trusts it)
    cert = replace(cert, about=CertificateAbout.now(scenario, scenario_path, route))
    save_certificate(cert, target)
    rel = ">" if cert.method == "ldl" else ">="
    rel_pq = ">" if prob.N <= LDL_MAX_SIZE or cert.method == "ldl" else ">="  # as in claim
    print(
        f"PROVEN: lambda_min(Phi) {rel} {_fmt(cert.margin_lower_bound)}, "
        f"lambda_min(P) {rel_pq} {_fmt(cert.P_lower_bound)}"
        + (f", lambda_min(Q) {rel_pq} {_fmt(cert.Q_lower_bound)}" if prob.lyapunov else "")
        + f" [{cert.method}]"
    )
    a = cert.about
    print(
        f"certificate written to {target} (scenario {a.scenario}, route {a.route}, "
        f"lagproof {a.lagproof_version}, {a.written})"
    )
    _scope_note(scenario_path, sampled)
    return 0


def _print_about(cert: Certificate, sc: Scenario | None) -> None:
    """The certificate's record of where it came from, labelled as not part of the proof."""
    a = cert.about
    if a is None:
        print(
            "record: none (a certificate written by the library or by a lagproof that did "
            "not record it); the proof below is checked from its exact data"
        )
        return
    print("record (descriptive, not verified; the proof is checked from the exact data):")
    rows = (
        ("scenario", a.scenario),
        ("scenario file", a.scenario_file),
        ("route", a.route),
        ("lagproof version", a.lagproof_version),
        ("written", a.written),
    )
    for label, value in rows:
        print(f"  {label:<17} {value}")
    if sc is not None and a.scenario != sc.name:
        print(
            f"  note: recorded for scenario {a.scenario!r}, checked against {sc.name!r} "
            "(the exact problem decides, not the name)"
        )


def _ok(flag: bool | None, absent: str) -> str:
    return absent if flag is None else str(flag)


#: Printed (and exit 1) when --check ran without --scenario and without --self-consistent-ok.
SELF_CONSISTENT_ONLY = "self-consistency only: not tied to a scenario"


#: ``format`` of a ``synthesize`` result (:meth:`lagproof.synthesis.SynthesisResult.to_json`).
SYNTHESIS_FORMAT = "lagproof-synthesis-1"


def _load_check_target(path: str) -> tuple[Certificate, dict | None]:
    """A certificate file, or a ``synthesize`` result and the certificate it carries."""
    from lagproof.numbers import load_json

    d = load_json(read_input(path, path), path)
    if isinstance(d, dict) and d.get("format") == SYNTHESIS_FORMAT:
        c = d.get("certificate")
        if not isinstance(c, dict):
            raise ValueError(f"{path}: a synthesis result without a certificate (not proven)")
        return Certificate.from_json(c), d
    return load_certificate(path), None


def _synthesis_expected(path: str, synthesis: dict, sc: Scenario) -> ExactProblem:
    """The problem a synthesis result claims: the scenario's H and forms, the best gains."""
    try:
        g = synthesis["best"]["gains"]
        mat = lambda M: [[Fraction(str(x)) for x in row] for row in M]  # noqa: E731
        K1, K2, beta = mat(g["K1"]), mat(g["K2"]), mat(g["beta"])
    except (KeyError, TypeError, ValueError, ZeroDivisionError) as exc:
        raise ValueError(f"{path}: best.gains is not a set of exact gains ({exc})") from exc
    p = sc.problem
    return ExactProblem(p.H, K1, K2, beta, p.form, p.lyapunov)


def _synthesis_inconsistencies(d: dict, proven: Fraction, sc: Scenario | None) -> list[str]:
    """Claims of a synthesis result that contradict its verified certificate or scenario."""
    r6 = lambda x: float(f"{x:.6g}")  # noqa: E731 (the result's own rounding)

    def num(x: Any) -> float | None:  # JSON numbers are read exactly (JsonFloat)
        try:
            return None if x is None else float(parse_exact(x, "value"))
        except (ValueError, TypeError):
            return None

    best = d.get("best") or {}
    out = []
    if d.get("proven") is not True:
        out.append(f"proven = {short(str(d.get('proven')))} beside a valid certificate")
    if num(best.get("certified_margin_float")) != r6(float(proven)):
        out.append(
            f"best.certified_margin_float {short(str(best.get('certified_margin_float')))} "
            f"is not {r6(float(proven))}"
        )
    if sc is not None and d.get("scenario") != sc.name:
        out.append(f"scenario {short(str(d.get('scenario')))} is not {sc.name!r}")
    ref = (d.get("reference") or {}).get("certified_margin")
    if ref is not None:
        try:
            ratio = r6(float(proven / Fraction(str(ref))))
        except (ValueError, ZeroDivisionError):
            ratio = None
        if num(best.get("ratio_to_reference")) != ratio:
            out.append(
                f"best.ratio_to_reference {short(str(best.get('ratio_to_reference')))} is not "
                f"best / reference certified margin = {ratio}"
            )
    return out


def _joint_margin(cert: Certificate) -> Fraction:
    vals = [cert.margin_lower_bound, cert.P_lower_bound]
    if cert.problem.lyapunov is not None:
        vals.append(cert.Q_lower_bound)
    return min(vals)


def _cmd_check(
    path: str,
    cert: Certificate,
    sc: Scenario | None,
    self_ok: bool,
    synthesis: dict | None = None,
) -> int:
    prob = cert.problem
    expected = None if sc is None else sc.problem
    if synthesis is None:  # a synthesis result records its scenario itself
        _print_about(cert, sc)
    if synthesis is not None and sc is not None:
        # a synthesis result certifies its best gains on the scenario's network and forms
        expected = _synthesis_expected(path, synthesis, sc)
        print(f"synthesis result: checking the certificate of its best gains on {sc.name}")
    if sc is not None:
        same = not problem_differences(prob, expected)
        print(f"problem {'matches' if same else 'DIFFERS FROM'} scenario {sc.name}")
    bits = entry_bits(prob.H, prob.K1, prob.K2, prob.beta, cert.P)
    est = require_affordable(prob.N, prob.n, "check", path, exact=cert.method, bits=bits)
    print(f"checking N = {prob.N}, n = {prob.n} [{cert.method}]: estimate {est.describe()}")
    chk = check_certificate(
        cert,
        expected=expected,
        expected_P=None if sc is None or synthesis is not None else sc.P,
    )
    rel = ">" if cert.method == "ldl" else ">="
    if chk.screened:
        print(f"{path}: {chk.message} (rejected before the exact verification)")
        return 1
    print(
        f"{path}: {chk.message} (Phi {chk.phi_ok}, P {chk.P_ok}, "
        f"Q {_ok(chk.Q_ok, 'not required')}, "
        f"smallest_pivot {_ok(chk.pivot_ok, 'not claimed')}; {chk.method}); "
        f"claimed lambda_min(Phi) {rel} {_fmt(cert.margin_lower_bound)}"
    )
    if not chk.valid:
        return 1
    if synthesis is not None:
        claimed = (synthesis.get("best") or {}).get("certified_margin")
        proven = _joint_margin(cert)
        try:
            ok = claimed is not None and Fraction(str(claimed)) == proven
        except (ValueError, ZeroDivisionError):
            ok = False
        if not ok:
            print(
                f"{path}: best.certified_margin {short(str(claimed))} is not the joint margin the "
                f"certificate proves ({proven}, ≈ {float(proven):.6g}): the result was edited"
            )
            return 1
        print(f"best.certified_margin = {float(proven):.6g} is the proven joint margin (exact)")
        bad = _synthesis_inconsistencies(synthesis, proven, sc)
        if bad:
            print(f"{path}: inconsistent with its own certificate: " + "; ".join(bad))
            return 1
        print(
            "not re-verified (float solver values and the reference's margin; rerun "
            "synthesize to reproduce them): reference.*, *.margin_float"
        )
    if sc is None:
        print(
            f"{SELF_CONSISTENT_ONLY}: the certificate proves its own stored problem, which "
            "was not compared with your network and gains; use --scenario SCENARIO.toml"
            + ("" if self_ok else " (exit 1; pass --self-consistent-ok to accept)")
        )
        return 0 if self_ok else 1
    if sc.P is not None:
        print("P equals the scenario's [lmi].P")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m lagproof``; returns the exit status (0, 1, 2 or 3).

    Parameters
    ----------
    argv : sequence of str or None, default None
        Command-line arguments without the program name (``["certify", "s.toml"]``);
        None reads ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 proven / certificate valid, 1 not proven, refuted or invalid
        (or self-consistent only), 2 bad input, 3 internal error (see the module
        docstring).
    """
    parser = argparse.ArgumentParser(
        prog="python -m lagproof",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser(
        "certify",
        help="certify Theorem 1's LMI for a scenario",
        description="exit status: 0 proven / valid, 1 not proven / refuted / invalid, "
        "2 bad input, 3 internal error",
    )
    c.add_argument("scenario", nargs="?", help="scenario TOML file")
    c.add_argument("--out", help="certificate path (default: SCENARIO.cert.json)")
    c.add_argument("--check", metavar="CERT.json", help="re-verify a stored certificate")
    c.add_argument(
        "--scenario",
        dest="against",
        metavar="SCENARIO.toml",
        help="with --check: the certificate's problem (and P, if the scenario gives one) "
        "must equal this scenario's exactly",
    )
    c.add_argument(
        "--self-consistent-ok",
        action="store_true",
        help="with --check and no --scenario: exit 0 for a self-consistent certificate "
        "(default: exit 1, since nothing ties it to your problem)",
    )
    c.add_argument(
        "--feasibility",
        action="store_true",
        help="only prove feasibility (fast route, no margin optimisation)",
    )
    c.add_argument(
        "--no-sampled-check",
        action="store_true",
        help="do not run the scenario's sampled loop for 2 s beside the certificate (the "
        "certificate's scope, Theorem 1's continuous-time loop, is still printed)",
    )
    from lagproof.commands import register, run  # synthesize, montecarlo, sweep

    register(sub)
    args = parser.parse_args(argv)
    if args.command != "certify":
        return run(args)
    _bind()
    if (args.scenario is None) == (args.check is None):
        parser.error("give either SCENARIO.toml or --check CERT.json [--scenario SCENARIO.toml]")
    if args.against is not None and args.check is None:
        parser.error("--scenario is only used with --check (certify takes SCENARIO.toml)")
    if args.self_consistent_ok and (args.check is None or args.against is not None):
        parser.error("--self-consistent-ok is only used with --check and without --scenario")
    if args.check is not None and (args.out is not None or args.feasibility):
        parser.error("--out and --feasibility are not used with --check")
    # 1. parse: any failure here is bad input (exit 2), never "not proven" (exit 1)
    try:
        if args.check:
            cert, synthesis = _load_check_target(args.check)
            sc = None if args.against is None else load_scenario(args.against, route="check")
        else:
            sc = load_scenario(args.scenario, route="feasibility" if args.feasibility else None)
            _target(args.scenario, args.out)  # refuse a bad --out before any work
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (RecursionError, MemoryError) as exc:
        print(
            f"error: input too large or too deeply nested ({type(exc).__name__})", file=sys.stderr
        )
        return 2
    except Exception as exc:  # malformed input that slipped past validation
        print(f"error: bad input ({type(exc).__name__}: {short(str(exc), 300)})", file=sys.stderr)
        return 2
    # 2. decide: a crash is reported as such (exit 3), never as a verdict
    try:
        if args.check:
            return _cmd_check(args.check, cert, sc, args.self_consistent_ok, synthesis)
        return _cmd_certify(
            sc, args.scenario, args.out, args.feasibility, not args.no_sampled_check
        )
    except CostError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(
            "error: out of memory; the cost estimate was too optimistic for this machine: "
            "use --feasibility or a smaller N (please report the scenario)",
            file=sys.stderr,
        )
        return 2
    except Exception as exc:
        print(f"internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
