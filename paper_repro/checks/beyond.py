"""Ledger entries decided by computations beyond the paper: gain synthesis, LMI maps, Monte Carlo.

Claims of the paper about gain selection (Remark 1), robustness (Abstract, Sect. 5)
and chattering robustness (Remark 2) are decided here by :mod:`lagproof.synthesis`
and :mod:`lagproof.robustness` on Example 1.  The sizes are reduced so that
``python -m paper_repro`` stays within its time budget (full-size runs are the
``python -m lagproof synthesize / montecarlo / sweep`` commands' job):

* margin map: Remark 1's scalar family ``K1 = K2 = K3 = k``, ``β`` on a
  :data:`MAP_SIZE` × :data:`MAP_SIZE` log grid (``k`` in :data:`MAP_K`, ``β`` in
  :data:`MAP_BETA`), every point decided exactly (``certify_feasible``);
* synthesis: per-joint family, :data:`SYNTH` (the CLI default uses 4 starts, 150 solves);
* Monte Carlo: :data:`MC_REPLICAS` replicas per perturbation family of
  :data:`FAMILIES` plus the nominal replica, each under law (3) with the paper's
  gains, law (12) with the paper's gains and law (3) with the synthesised gains, all in
  one stacked network; horizon :data:`MC_HORIZON` s, base sampling :data:`MC_SAMPLE` s
  (ZOH, ``hold`` multiples of it), residual over the last 10 %.

Every computation is cached per process (the figures ``fig9``/``fig10`` and the ledger
share it).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from lagproof.lmi import Gains
from lagproof.provenance import Choice, isolated, memo, record
from lagproof.report import fmt
from lagproof.robustness import monte_carlo
from lagproof.scenario.model import (
    LawSpec,
    MonteCarloSetup,
    PerturbationRanges,
    RunSettings,
)
from lagproof.stats import decide_rate, replicas_to_decide
from lagproof.synthesis import GainFamily, margin_map, synthesize
from paper_repro.checks.simulation import (
    F_CUT,
    QUALITATIVE_REL,
    RESIDUAL_FRACTION,
    SMOOTH_HF_SHARE,
    STRICT_REL,
)
from paper_repro.data import EXAMPLE1
from paper_repro.examples import example1_problem, example1_scenario
from paper_repro.ledger import STATUSES, Claim, Reading, decision, verdict

__all__ = [
    "FAMILIES",
    "MAP_BETA",
    "MAP_K",
    "MAP_SIZE",
    "MC_HORIZON",
    "MC_REPLICAS",
    "MC_SAMPLE",
    "ROBUST_FACTOR",
    "SYNTH",
    "claims",
    "example1_montecarlo_setup",
    "example1_problem",
    "margin_map_ex1",
    "montecarlo_ex1",
    "robustness_claims",
    "synthesis_claims",
    "synthesis_ex1",
]

NB7 = "notebooks/07_gain_synthesis.ipynb"
NB8 = "notebooks/08_robustness.ipynb"
TSY = "tests/test_synthesis.py"
TRO = "tests/test_robustness.py"
ROUND = 6

#: Margin map grid (Remark 1's scalar family), log-spaced.
MAP_SIZE = 8
MAP_K = tuple(float(x) for x in np.geomspace(0.02, 0.6, MAP_SIZE))
MAP_BETA = tuple(float(x) for x in np.geomspace(0.3, 10.0, MAP_SIZE))
#: Synthesis budget in paper_repro (reference + embedded scalar optimum as starts).
SYNTH = {"family": "per-joint", "starts": 2, "max_evals": 30}
#: Monte Carlo sizes in paper_repro: replicas per family of the descriptive readings (too
#: few to decide anything; the deciding run is :func:`montecarlo_robust`).
MC_REPLICAS = 5
MC_HORIZON = Choice(
    "mc-horizon",
    40.0,
    (20.0, 120.0),
    "seconds simulated per Monte Carlo replica: long enough for the nominal loop to settle "
    "near its residual; the verdicts are relative to the nominal replica at the same horizon",
    "s",
    explored=False,
)
MC_SAMPLE = Choice(
    "mc-zoh-period",
    2e-3,
    (1e-3, 5e-3),
    "ZOH sampling period of the Monte Carlo (the paper states none; 1 ms in the figures' "
    "runs, see ex1-sampling-choice for how the tracking verdicts move with it)",
    "s",
    explored=False,
)
#: A perturbed replica tracks robustly when it does not blow up and its residual error is at
#: most this factor times the nominal replica's at the same (short) horizon: bounded
#: degradation (the nominal run itself is still converging at MC_HORIZON).
ROBUST_FACTOR = Choice(
    "robust-residual-factor",
    2.0,
    (1.5, 4.0),
    "'robust' read as bounded degradation: a perturbed replica keeps tracking when its "
    "residual is at most this multiple of the nominal replica's (1.5x to 4x)",
)
#: "Robust" holds when the probability that a disturbed replica fails is below this, proven
#: by the exact binomial bound at CONFIDENCE.
ROBUST_FAILURE_RATE = Choice(
    "robust-failure-rate",
    0.05,
    (0.05, 0.1),
    "a robustness statement tolerates rare failures: at most 5-10 % of the disturbances "
    "drawn may break the tracking",
    "probability",
)
#: Confidence of the Clopper–Pearson bounds (one-sided).
CONFIDENCE = 0.95
#: Replicas of the deciding run: the fewest for which zero failures prove a failure rate
#: below the default ROBUST_FAILURE_RATE at CONFIDENCE (59).
ROBUST_REPLICAS = replicas_to_decide(ROBUST_FAILURE_RATE.default, CONFIDENCE)
#: The deciding family: the uncertain disturbance of the claim (1-5x the amplitude, beyond
#: the bound f*, 0.5-3x the frequency).
ROBUST_FAMILY = "disturbance"
#: The choices the Monte Carlo's settings hold at their defaults (example1_montecarlo_setup).
MC_SETTINGS = (MC_HORIZON, MC_SAMPLE, RESIDUAL_FRACTION, F_CUT)
#: Perturbation families of the Monte Carlo (each varies one thing; "all" varies everything).
FAMILIES = {
    "initial conditions": PerturbationRanges(initial_q=0.5, initial_dq=0.5, initial_est=0.5),
    "model and plant": PerturbationRanges(plant=0.1, model=0.2),
    "disturbance": PerturbationRanges(disturbance_scale=(1.0, 5.0), disturbance_freq=(0.5, 3.0)),
    "sampling": PerturbationRanges(hold=(1, 5)),
    "noise": PerturbationRanges(noise_q=(0.0, 2e-3), noise_dq=(0.0, 2e-2)),
    "all": PerturbationRanges(
        initial_q=0.2,
        initial_dq=0.2,
        plant=0.1,
        model=0.1,
        disturbance_scale=(1.0, 3.0),
        disturbance_freq=(0.5, 2.0),
        hold=(1, 3),
        noise_q=(0.0, 1e-3),
        noise_dq=(0.0, 1e-2),
    ),
}


def _r(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if not np.isfinite(x) else float(fmt(x, ROUND))


@memo
def synthesis_ex1():
    """Per-joint synthesis for Example 1 at the paper's controller scale (:data:`SYNTH`)."""
    return synthesize(example1_problem(), **SYNTH)


@memo
def margin_map_ex1():
    """Remark 1's scalar family on Example 1's graph, every grid point decided exactly."""
    prob = example1_problem()
    fam = GainFamily("scalar", 4, 2)
    return margin_map(
        prob.H_float(), fam, ("k", "beta"), MAP_K, MAP_BETA, reference=prob.gains(), exact=True
    )


def example1_montecarlo_setup(settings: RunSettings | None = None) -> MonteCarloSetup:
    """Example 1 as a Monte Carlo setup: :func:`paper_repro.examples.example1_scenario`'s."""
    return example1_scenario().setup(
        settings=settings
        or RunSettings(
            horizon=MC_HORIZON.held,
            sample_period=MC_SAMPLE.held,
            record_every=25,
            fine_window=5.0,
            segment=MC_HORIZON.held,
            # the metrics are computed inside the Monte Carlo: at the defaults (held)
            residual_fraction=RESIDUAL_FRACTION.held,
            f_cut=F_CUT.held,
        )
    )


@memo
def montecarlo_ex1():
    """Rows of the Example 1 Monte Carlo (nominal + :data:`FAMILIES`, three law variants).

    Its provenance is charged per variant by :func:`_rows` (the run itself is isolated).
    """
    with isolated():
        return _montecarlo_ex1()


def _montecarlo_ex1():
    setup = example1_montecarlo_setup()
    syn: Gains = synthesis_ex1().best.gains()
    law = setup.law
    variants = {
        "eq3-paper": law,
        "eq12-paper": law.with_equation("12"),
        "eq3-synthesised": LawSpec(
            "3",
            K1=syn.K1,
            K2=syn.K2,
            beta=syn.beta,
            K3=law.K3,
            gamma=law.gamma,
            coupling=law.coupling,
        ),
    }
    ranges = [PerturbationRanges()]
    groups = ["nominal"]
    for name, r in FAMILIES.items():
        ranges += [r] * MC_REPLICAS
        groups += [name] * MC_REPLICAS
    return monte_carlo(setup, ranges, len(ranges), seed=2024, variants=variants, groups=groups)


def _rows(variant: str, group: str | None = None) -> list[dict]:
    """The Monte Carlo rows of one variant, charged with that variant's provenance only."""
    record(*montecarlo_ex1().corrections[variant])
    record(*MC_SETTINGS)  # held at their defaults inside the isolated run
    if variant == "eq3-synthesised":
        synthesis_ex1()  # its gains come from the synthesis: charged with what it used
    return [
        r
        for r in montecarlo_ex1().rows
        if r["variant"] == variant and (group is None or r["group"] == group)
    ]


#: The deciding run's variants: law (3) as printed (eq. (3)'s coupling with b_i0 inside the
#: sum, eq. (9) read as the assignment f̂ = γW) and as corrected (compact coupling, rate
#: adaptation), the paper's gains.
ROBUST_VARIANTS = ("eq3-printed", "eq3-corrected")


#: Disturbed replicas of the printed law: its nominal loop already fails to track (a
#: deterministic counterexample decides it), so these only show that the failure persists.
PRINTED_REPLICAS = 5


@memo
def montecarlo_robust(variant: str = "eq3-corrected"):
    """The deciding Monte Carlo of "law (3) is robust" for one variant of :data:`ROBUST_VARIANTS`.

    The nominal replica and :data:`ROBUST_REPLICAS` disturbed ones (family
    :data:`ROBUST_FAMILY`) for law (3) as corrected; the nominal one and the first
    :data:`PRINTED_REPLICAS` of the same draws for law (3) as printed.  Its provenance is
    charged by :func:`_robust_rows`.
    """
    if variant not in ROBUST_VARIANTS:
        raise ValueError(f"variant must be one of {ROBUST_VARIANTS}, got {variant!r}")
    with isolated():
        setup = example1_montecarlo_setup()
        law = setup.law
        printed = variant == "eq3-printed"
        spec = replace(law, coupling="printed", adaptation="printed") if printed else law
        n = PRINTED_REPLICAS if variant == "eq3-printed" else ROBUST_REPLICAS
        ranges = [PerturbationRanges()] + [FAMILIES[ROBUST_FAMILY]] * n
        groups = ["nominal"] + [ROBUST_FAMILY] * n
        # the same seed: replica r draws the same perturbation for both variants
        return monte_carlo(
            setup, ranges, len(ranges), seed=2026, variants={variant: spec}, groups=groups
        )


def _robust_rows(variant: str, group: str) -> list[dict]:
    """Rows of the deciding run for one variant and group, charged with its provenance."""
    res = montecarlo_robust(variant)
    record(*res.corrections[variant])
    record(*MC_SETTINGS)  # held at their defaults inside the isolated run
    return [r for r in res.rows if r["variant"] == variant and r["group"] == group]


def _amplitude() -> float:
    """Smallest leader amplitude (rad) of Example 1 (half peak-to-peak, per joint)."""
    return float(min(EXAMPLE1["leader"]["amp"]))


def _tracks(r: dict) -> bool:
    return (
        r["status"] in ("ok", "not_settled")
        and r["residual_q"] <= QUALITATIVE_REL.value * _amplitude()
    )


def _remark1_lmi_claim() -> Claim:
    mp = margin_map_ex1()
    pts = mp.points()
    found = [p for p in pts if p.margin > 0]
    proven = [p for p in pts if p.proven]
    missed = [p for p in pts if p.proven and p.margin <= 0]  # feasible, solver did not find it
    unproven = [p for p in found if not p.proven]  # solver's P could not be certified
    holds = not missed and not unproven
    return Claim(
        id="remark1-lmi-tools-find-feasible",
        paper_ref="Sect. 3.1, Remark 1",
        statement="For fixed gains, LMI tools compute the feasible solution of Φ > 0 whenever "
        "there is one (decided on Remark 1's scalar family on Example 1's graph: every exactly "
        "feasible grid point is found by the interior-point solver, and every solver solution "
        "is certified exactly).",
        # a missed or uncertified point is a counterexample to "computes the feasible solution"
        status=verdict(holds),
        reason=f"{len(found)} of {len(pts)} grid points feasible, all found by the solver and "
        f"all certified exactly; {len(missed)} missed (for fixed gains the LMI is convex)",
        paper_value="the feasible solution can always be found out by the use of the LMI tools",
        reproduced_value={
            "grid_points": len(pts),
            "solver_feasible": len(found),
            "exactly_proven": len(proven),
            "feasible_not_found": len(missed),
            "found_not_certified": len(unproven),
            "k_range": [MAP_K[0], MAP_K[-1]],
            "beta_range": [MAP_BETA[0], MAP_BETA[-1]],
            "smallest_positive_margin": _r(min((p.margin for p in found), default=None)),
        },
        evidence=(f"{TSY}::test_margin_map", f"{TSY}::test_margin_matches_conic_solver", NB7),
        notes=(
            'Quote: "Explicitly, if Φ > 0 contains feasible solution, then the feasible solution '
            'can always be found out by the use of the LMI tools". '
            f"On the {MAP_SIZE} x {MAP_SIZE} grid k in [{MAP_K[0]:g}, {MAP_K[-1]:g}], beta in "
            f"[{MAP_BETA[0]:g}, {MAP_BETA[-1]:g}] (K1 = K2 = K3 = k): {len(found)} points with a "
            f"positive float margin (structured barrier solver, joint normalisation), "
            f"{len(proven)} proven feasible exactly (rational P), {len(missed)} feasible points "
            f"the solver missed, {len(unproven)} solver solutions that could not be certified. "
            "For a fixed gain the LMI is convex, so an interior-point method finds a strictly "
            "feasible P whenever one exists up to its tolerance; points with margins below that "
            "tolerance are where 'always' can fail numerically."
        ),
    )


def _gains_exist_claim() -> Claim:
    res = synthesis_ex1()
    f = lambda x: None if x is None else _r(float(x))  # noqa: E731
    S = res.best.gains()
    return Claim(
        id="remark1-gains-exist",
        paper_ref="Sect. 3.1, Remark 1; Sect. 4, Example 1",
        statement="There exist control gains and P > 0 such that Φ > 0 (gains synthesised for "
        "Example 1 and certified exactly; the paper's gains compared on the same scale).",
        status=verdict(res.proven),
        paper_value="there exist control gains and P > 0, such that Φ > 0",
        reproduced_value={
            "normalisation": res.normalisation,
            "controller_scale_sigma": _r(res.scale),
            "paper_gains_certified_margin": f(res.reference_certified),
            "paper_controller_best_split_certified_margin": f(res.split_certified),
            "synthesised_certified_margin": f(res.certified),
            "ratio_synthesised_to_paper": _r(res.improvement),
            "synthesised_K1_plus_K2": [_r(v) for v in (S.K1 + S.K2)[0]],
            "synthesised_beta": [_r(v) for v in S.beta[0]],
            "synthesised_K1": [_r(v) for v in S.K1[0]],
            "box_factor": res.box,
        },
        evidence=(f"{TSY}::test_synthesize_per_joint_improves_and_certifies", NB7),
        notes=(
            'Quote: "thus, there exist control gains and P > 0, such that Φ > 0". '
            "Certified joint margins (min of the exact bounds on λ_min Φ, λ_min P, "
            "λ_min(PH + HᵀP)) "
            f"at the paper's controller scale σ = {res.scale:.4g}: paper's gains "
            f"{f(res.reference_certified)}, the same controller with its best K1/K2 split "
            f"{f(res.split_certified)} (law (3) sees only K1 + K2), synthesised gains "
            f"{f(res.certified)} (x{_r(res.improvement)}). Search: {SYNTH['starts']} "
            f"pattern-search runs of at most {SYNTH['max_evals']} margin solves "
            "(reduced for paper_repro)."
        ),
    )


def _closed_loop_claim() -> Claim:
    nom = {v: _rows(v, "nominal")[0] for v in ("eq3-paper", "eq3-synthesised")}
    keys = ("residual_q", "settling_time", "chattering_tv", "chattering_hf", "peak_torque")
    val = {v: {k: _r(r[k]) for k in keys} | {"status": r["status"]} for v, r in nom.items()}
    tracks = _tracks(nom["eq3-synthesised"])
    val["decisions"] = [
        decision(
            "synthesised residual <= qualitative limit x leader amplitude",
            nom["eq3-synthesised"]["residual_q"],
            "<=",
            QUALITATIVE_REL.value * _amplitude(),
        )
    ]
    a, b = nom["eq3-paper"], nom["eq3-synthesised"]
    inst = verdict(tracks, partial=True)  # tracking with a non-vanishing residual: partially
    return Claim(
        id="remark1-certified-gains-track",
        paper_ref="Sect. 3.1, Remark 1 (with Theorem 1); Sect. 4, Example 1",
        statement="Gains certified by Φ > 0 yield an effective adaptive tracking scheme: Example 1 "
        "under law (3) with the synthesised (larger-margin) gains tracks the leader.",
        # the sentence is general (gains certified by Φ > 0 yield tracking, by Theorem 1): one
        # run is an instance, which can refute it but not reproduce it; Theorem 1's conclusion
        # is not checkable (thm1-conclusion)
        status="refuted" if inst == "refuted" else "not_checkable",
        readings=(Reading("Example 1, synthesised gains (one instance)", b["residual_q"], inst),),
        quantitative=True,
        reason="general (certified gains track, by Theorem 1, whose last step is not checkable: "
        f"thm1-conclusion); on Example 1, one instance, {inst}: "
        f"the synthesised gains track to a residual of {b['residual_q']:.3g} rad (paper's "
        f"gains {a['residual_q']:.3g} rad), settling in {b['settling_time']:.3g} s instead of "
        f"{a['settling_time']:.3g} s: bounded, not vanishing",
        paper_value="thereby to yield an effective adaptive tracking scheme by Theorem 1",
        reproduced_value={"horizon_s": MC_HORIZON.held, "sample_period_s": MC_SAMPLE.held, **val},
        evidence=(f"{TSY}::test_compare_closed_loop_matches_direct_run", NB7),
        notes=(
            'Quote: "and thereby to yield an effective adaptive tracking scheme by Theorem 1". '
            f"Nominal Example 1, {MC_HORIZON.held:g} s at ZOH {MC_SAMPLE.held * 1e3:g} ms: "
            "synthesised vs "
            f"paper's gains -- residual max|q - q0| {b['residual_q']:.3g} vs {a['residual_q']:.3g} "
            f"rad, settling (|q - q0| < 0.05) {b['settling_time']:.3g} vs {a['settling_time']:.3g} "
            f"s, chattering TV {b['chattering_tv']:.3g} vs {a['chattering_tv']:.3g} N m/s, peak "
            f"torque {b['peak_torque']:.3g} vs {a['peak_torque']:.3g} N m. A larger certified "
            "margin buys faster convergence here, not a smaller residual or less chattering."
        ),
    )


def _robust(r: dict, nominal: dict) -> bool:
    """Not diverged and residual at most ROBUST_FACTOR x the nominal replica's."""
    finished = r["status"] in ("ok", "not_settled")
    return finished and r["residual_q"] <= ROBUST_FACTOR.value * nominal["residual_q"]


def _nominal_status(r: dict) -> str:
    """Tracking of a nominal replica, judged as ex1-eq3-tracking is (limits of the amplitude)."""
    finished = r["status"] in ("ok", "not_settled")
    rel = r["residual_q"] / _amplitude() if finished else float("inf")
    if rel > QUALITATIVE_REL.value:
        return "refuted"  # it does not follow the leader: nothing to keep robustly
    return verdict(True, partial=rel > STRICT_REL.value)


def _robust_variant(variant: str) -> dict:
    """Nominal behaviour first, then the exact binomial decision on the disturbed replicas."""
    nominal = _robust_rows(variant, "nominal")[0]
    rs = _robust_rows(variant, ROBUST_FAMILY)
    nominal_status = _nominal_status(nominal)
    # a disturbed replica keeps the nominal behaviour: no blow-up, bounded degradation; the
    # claim's status is then capped by how well the nominal loop tracks
    fails = sum(not _robust(r, nominal) for r in rs)
    # the replica whose residual ratio lies closest to the factor: how far the count is from
    # changing (rounding cannot move it across unless this margin is tiny)
    ratios = [r["residual_q"] / nominal["residual_q"] for r in rs if r["status"] != "diverged"]
    closest = min(ratios, key=lambda x: abs(x - ROBUST_FACTOR.value), default=None)
    dec = decide_rate(fails, len(rs), ROBUST_FAILURE_RATE.value, CONFIDENCE)
    status = {"holds": "reproduced", "fails": "refuted", "undecided": "not_reproduced"}[dec.outcome]
    # robust tracking is never better established than the nominal tracking it keeps
    worst = max((status, nominal_status), key=STATUSES.index)
    return {
        "nominal": {
            "residual_q": _r(nominal["residual_q"]),
            "relative_to_amplitude": _r(nominal["residual_q"] / _amplitude()),
            "status": nominal["status"],
            "tracking": nominal_status,
        },
        "disturbed": {
            **dec.to_dict(),
            "diverged": sum(r["status"] == "diverged" for r in rs),
            "residual_q_max": _r(max((r["residual_q"] for r in rs), default=float("nan"))),
            "message": dec.message,
        },
        "status": worst,
        "closest_ratio": _r(closest),
    }


def _robust_claim() -> Claim:
    printed = _robust_variant("eq3-printed")
    corrected = _robust_variant("eq3-corrected")
    # the readings' families (5 replicas each: descriptive, too few to decide)
    nominal = _rows("eq3-paper", "nominal")[0]
    readings = [
        Reading(
            name=f"{label}: nominal tracking, failed/disturbed replicas, 95 % upper bound on "
            "the failure rate",
            value=[
                v["nominal"]["tracking"],
                v["disturbed"]["failures"],
                v["disturbed"]["replicas"],
                v["disturbed"]["failure_rate_upper"],
            ],
            status=v["status"],
        )
        for label, v in (
            ("as printed (coupling with b_i0 inside the sum, eq. (9) as an assignment)", printed),
            ("as corrected (compact coupling, rate adaptation)", corrected),
        )
    ]
    per = {}
    for g in FAMILIES:
        rs = _rows("eq3-paper", g)
        ok = sum(_robust(r, nominal) for r in rs)
        dec = decide_rate(len(rs) - ok, len(rs), ROBUST_FAILURE_RATE.value, CONFIDENCE)
        per[g] = {
            "replicas": len(rs),
            "diverged": sum(r["status"] == "diverged" for r in rs),
            "robust": ok,
            "failure_rate_bounds": [_r(dec.lower), _r(dec.upper)],
            "residual_q_max": _r(max((r["residual_q"] for r in rs), default=None)),
        }
        readings.append(
            Reading(
                name=f"{g} (descriptive, {len(rs)} replicas): robust / replicas, 95 % bounds "
                "on the failure rate",
                value=[ok, len(rs), per[g]["failure_rate_bounds"]],
                status={"holds": "reproduced", "fails": "refuted"}.get(
                    dec.outcome, "not_checkable"
                ),
            )
        )
    d = corrected["disturbed"]
    status = corrected["status"]
    return Claim(
        id="abstract-eq3-robust",
        paper_ref="Abstract; Sect. 3.1, Remark 2; Sect. 5",
        statement="Law (3) is robust with respect to the uncertain disturbance: under disturbances "
        "of 1-5x the nominal amplitude (beyond the bound f*) and 0.5-3x its frequency, Example 1 "
        "keeps its nominal tracking with bounded degradation, except with a small probability "
        "(decided by an exact binomial bound; judged as printed and as corrected).",
        status=status,
        quantitative=True,
        reason=f"printed law: nominal {printed['nominal']['tracking']}; corrected: nominal "
        f"{corrected['nominal']['tracking']}, {d['failures']}/{d['replicas']} disturbed replicas "
        f"degrade, failure rate in [{d['failure_rate_lower']:.2g}, {d['failure_rate_upper']:.2g}]"
        f" ({d['outcome']} at {d['p_max']:g})",
        paper_value="the adaptive control algorithm for uncertain external disturbance systems "
        "is robust",
        reproduced_value={
            "as_printed": printed,
            "as_corrected": corrected,
            "robust_factor": ROBUST_FACTOR.value,
            "tolerated_failure_rate": ROBUST_FAILURE_RATE.value,
            "confidence": CONFIDENCE,
            "horizon_s": MC_HORIZON.held,
            "descriptive_families": per,
            "decisions": [
                decision(
                    "corrected law: 95 % upper bound on the disturbed failure rate < tolerated",
                    max(d["failure_rate_upper"], 1e-12),
                    "<",
                    ROBUST_FAILURE_RATE,
                ),
                *(
                    [
                        decision(
                            "corrected law: the disturbed replica closest to the robust "
                            "factor, residual / nominal residual <= factor",
                            corrected["closest_ratio"],
                            "<=",
                            ROBUST_FACTOR,
                        )
                    ]
                    if corrected["closest_ratio"] is not None
                    else []
                ),
            ],
        },
        readings=readings,
        evidence=(f"{TRO}::test_failures_are_counted_not_dropped", "tests/test_stats.py", NB8),
        notes=(
            'Quote (Abstract): "the adaptive control algorithm for uncertain external disturbance '
            'systems is robust"; (Sect. 5): "the tracking adaptive algorithm for Lagrange systems '
            'with uncertain disturbance is robust". Nominal behaviour first: as printed, '
            f"residual {printed['nominal']['residual_q']} rad "
            f"({printed['nominal']['relative_to_amplitude']} of the amplitude, "
            f"{printed['nominal']['tracking']}); as corrected, "
            f"{corrected['nominal']['residual_q']} rad "
            f"({corrected['nominal']['relative_to_amplitude']}, "
            f"{corrected['nominal']['tracking']}). Robust = a disturbed replica does not blow up "
            f"and its residual is at most {ROBUST_FACTOR.value:g} x the nominal replica's; the "
            f"claim holds when the failure probability is below {ROBUST_FAILURE_RATE.value:g}, "
            f"proven by the one-sided Clopper-Pearson bound at {CONFIDENCE:.0%} "
            f"({ROBUST_REPLICAS} replicas: zero failures prove it). As printed, the nominal "
            "run decides (a deterministic counterexample: it does not track); its first "
            f"{PRINTED_REPLICAS} disturbed replicas only show the failure persists: "
            f"{printed['disturbed']['message']}. As corrected: {d['message']}. The status is "
            "the corrected law's, capped by its nominal tracking (robust tracking is never "
            "better established than the tracking it keeps). Descriptive families "
            f"({MC_REPLICAS} replicas each, too few to decide): "
            + "; ".join(
                f"{g}: {v['robust']}/{v['replicas']} robust, {v['diverged']} diverged"
                for g, v in per.items()
            )
            + "."
        ),
    )


def _chattering_claim() -> Claim:
    a = {(r["replica"]): r for r in _rows("eq3-paper")}
    b = {(r["replica"]): r for r in _rows("eq12-paper")}
    fin = ("ok", "not_settled")
    both = [k for k in a if a[k]["status"] in fin and b[k]["status"] in fin]
    less = [k for k in both if a[k]["chattering_tv"] < b[k]["chattering_tv"]]
    free = [k for k in both if a[k]["chattering_hf"] < SMOOTH_HF_SHARE.value]
    ratio = [a[k]["chattering_tv"] / b[k]["chattering_tv"] for k in both]
    holds = bool(both) and len(less) == len(both)
    return Claim(
        id="remark2-eq3-chattering-robust",
        paper_ref="Sect. 3.1, Remark 2; Abstract; Sect. 5",
        statement="Law (3) eliminates the chattering of law (12) robustly: under every perturbed "
        "replica of Example 1, law (3)'s torque chatters less than law (12)'s (same draws), "
        "and is chattering-free.",
        # "eliminate" is decided by chattering-free replicas (as ex1-eq3-chattering-free); the
        # reduction against law (12) is reported, it is not what the sentence says
        status=verdict(holds and len(free) == len(both)),
        quantitative=True,
        reason=f"law (3) chatters less than law (12) in {len(less)}/{len(both)} paired replicas "
        f"but is chattering-free in {len(free)}/{len(both)}: reduced, not eliminated",
        paper_value="the adaptive control input (3) can efficiently eliminate the chattering "
        "phenomena during tracking",
        reproduced_value={
            "paired_replicas": len(both),
            "eq3_less_tv_than_eq12": len(less),
            "eq3_chattering_free": len(free),
            "tv_ratio_eq3_over_eq12_median": _r(float(np.median(ratio))) if ratio else None,
            "tv_ratio_eq3_over_eq12_max": _r(float(np.max(ratio))) if ratio else None,
            # "chattering-free in every replica" is decided by the replica with most HF energy
            "decisions": [
                decision(
                    "largest HF share of law (3) over paired replicas < smooth limit",
                    max(a[k]["chattering_hf"] for k in both),
                    "<",
                    SMOOTH_HF_SHARE,
                )
            ]
            if both
            else [],
        },
        evidence=(f"{TRO}::test_variants_share_one_network_and_the_draws", NB8),
        notes=(
            'Quote: "the adaptive control input (3) can efficiently eliminate the chattering '
            "phenomena during tracking because of the smoothness of the term η∘η∘sgn(η), ... so "
            "the proposed control algorithm guarantees robustness with respect to uncertain "
            'disturbance". '
            f"Paired Monte Carlo replicas (same draws for both laws): law (3) has less torque "
            f"total variation than law (12) in {len(less)} of {len(both)}, median TV ratio "
            f"{_r(float(np.median(ratio))) if ratio else 'n/a'}; chattering-free (energy share "
            f"above {F_CUT.held:g} Hz < {SMOOTH_HF_SHARE.value:g}) in {len(free)} of {len(both)}: "
            "law (3) keeps the discontinuous "
            "f̂∘sgn(M⁻¹η) term, so it reduces chattering without removing it."
        ),
    )


def synthesis_claims() -> list[Claim]:
    """The gain-selection entries of Remark 1 decided without simulation (map, synthesis)."""
    return [_remark1_lmi_claim(), _gains_exist_claim()]


def robustness_claims() -> list[Claim]:
    """The entries decided by the Monte Carlo: certified gains in closed loop, robustness
    (Abstract, Sect. 5) and chattering robustness (Remark 2)."""
    return [_closed_loop_claim(), _robust_claim(), _chattering_claim()]


def claims() -> list[Claim]:
    """Ledger entries of this module (see the module docstring for the sizes)."""
    return synthesis_claims() + robustness_claims()
