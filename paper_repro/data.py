"""The paper as data: every example's printed parameters, gains and initial conditions.

Everything the paper prints that the reproduction uses lives here, once.  The
values are the paper's values *to compare against or to start from*; no
reproduced result is ever stored here.  Where the paper leaves something
unspecified, the choice is recorded in :data:`UNSPECIFIED` with a reason.

Conventions
-----------
Agents are numbered ``i = 1..N`` in the paper and ``0..N-1`` in arrays.
Joint angles are measured from the horizontal (the printed gravity vector has
``cos q1`` and ``cos(q1 + q2)``), gravity acts in the plane of motion.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "EXAMPLE1",
    "EXAMPLE2",
    "FIG8_WINDOWS",
    "H_PRINTED",
    "PRINTED_EQ22",
    "PRINTED_REGRESSOR_EX2",
    "PRINTED_THETA",
    "UNSPECIFIED",
    "example_arm_parameters",
]

#: Sect. 4, Example 1 (and "the same as Example 1" in Example 2): printed H = L + B.
H_PRINTED = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 2.0, 0.0, -1.0],
        [0.0, -1.0, 1.0, 0.0],
        [-1.0, 0.0, -1.0, 2.0],
    ]
)

#: Printed grouped parameters Θ_i1..Θ_i5 of Example 1, as sympy-parsable strings in the
#: names m1, m2, l1, l2, lc1, lc2, J1, J2 (agent index dropped).
PRINTED_THETA = (
    "m1*lc1**2 + m2*(l1**2 + lc2**2) + J1 + J2",
    "m2*l1*lc2",
    "m2*lc2**2 + J2",
    "m1*lc1 + m2*l1",
    "m2*lc2",
)

#: Printed eq. (22) matrices in the Θ's (names T1..T5), q1, q2, dq1, dq2, g.
#: "q_{i12}" is q1 + q2 and "\dot q_{i12}" is dq1 + dq2 as the paper defines them.
PRINTED_EQ22 = {
    "M": (
        ("T1 + 2*T2*cos(q2)", "T3 + T2*cos(q2)"),
        ("T3 + T2*cos(q2)", "T3"),
    ),
    "C": (
        ("-T2*sin(q2)*dq2", "-T2*(dq1 + dq2)*sin(q2)"),
        ("T2*sin(q2)*dq1", "0"),
    ),
    "G": ("T4*g*cos(q1) + T5*g*cos(q1 + q2)", "T5*g*cos(q1 + q2)"),
}

#: Printed regressor of Example 2 (Sect. 4), as Y_i (2 x 5) after undoing the printed
#: transpose; v1, v2 stand for v*_{i1}, v*_{i2} and dv1, dv2 for their derivatives.
PRINTED_REGRESSOR_EX2 = (
    (
        "dv1",
        "(2*dv1 + dv2)*cos(q2) - (v1*dq2 + v2*(dq1 + dq2))*sin(q2)",
        "dv2",
        "g*cos(q1)",
        "g*cos(q1 + q2)",
    ),
    (
        "0",
        "v1*cos(q2) + v1*dq1*sin(q2)",
        "dv1 + dv2",
        "0",
        "g*cos(q1 + q2)",
    ),
)

#: Example 1 (Sect. 4): disturbance-rejecting law (3), Figs. 2-4.
EXAMPLE1 = {
    "N": 4,
    "n": 2,
    "g": 9.8,
    # m_{i1} = 1.2 + 0.2 i, m_{i2} = 1.4 + 0.12 i, l_{i1} = 1.8 + 0.08 i, l_{i2} = 2.3 + 0.04 i
    "mass_law": ((1.2, 0.2), (1.4, 0.12)),
    "length_law": ((1.8, 0.08), (2.3, 0.04)),
    "gamma": 0.8,
    # K1 = 0.08 (diag(1.4, 0.76) ⊗ I4), K2 = 0.12 (diag(0.98, 0.86) ⊗ I4),
    # beta = 2.5 (diag(0.97, 1.2) ⊗ I4): per-joint factors, scalar prefactors
    "K1": (0.08, (1.4, 0.76)),
    "K2": (0.12, (0.98, 0.86)),
    "beta": (2.5, (0.97, 1.2)),
    # Printed P (4 digits), columns P1..P4 (P is symmetric as printed)
    "P": np.array(
        [
            [1.2487, -0.1094, -0.0097, -0.2822],
            [-0.1094, 1.5542, -0.2964, -0.1155],
            [-0.0097, -0.2964, 1.1582, -0.3607],
            [-0.2822, -0.1155, -0.3607, 1.6041],
        ]
    ),
    "lambda_min_Phi": 0.0061,  # printed λ1(Φ)
    # q0(t) = [0.21 sin(0.82 t), 0.2 + 0.26 cos(0.5 t)] rad
    "leader": {
        "amp": (0.21, 0.26),
        "freq": (0.82, 0.5),
        "offset": (0.0, 0.2),
        "kind": ("sin", "cos"),
    },
    # f_i = 0.6 [0.25 sin(0.9 t + 0.02 i), 0.5 cos(0.6 t + 0.03 i)]
    "disturbance": {
        "scale": 0.6,
        "amp": (0.25, 0.5),
        "freq": (0.9, 0.6),
        "phase_per_agent": (0.02, 0.03),
        "kind": ("sin", "cos"),
    },
    # [q_i(0), dq_i(0), fhat_i(0)] for i = 1..4, printed order
    "x0": np.array(
        [
            -1.7327,
            1.4017,
            -1.2887,
            -1.8803,
            0.9257,
            0.1361,
            -0.9059,
            -0.5362,
            -1.9585,
            1.5468,
            1.4541,
            -0.9930,
            0.2679,
            -1.3729,
            0.3675,
            -0.6856,
            0.6245,
            1.4445,
            0.2605,
            1.9119,
            1.1573,
            -1.3996,
            1.3221,
            -1.2425,
        ]
    ),
    "x0_interval": (-2.01, 1.9),  # printed "in (-2.01, 1.9)"
}

#: Example 2 (Sect. 4): parameter-adaptive law (14)-(15), Figs. 6-8.
EXAMPLE2 = {
    "N": 4,
    "n": 2,
    "g": 9.8,
    # m_{i1} = 1.2 + 0.31 i, m_{i2} = 1.1 + 0.25 i, l_{i1} = 1.3 + 0.33 i, l_{i2} = 2.5 + 0.15 i
    "mass_law": ((1.2, 0.31), (1.1, 0.25)),
    "length_law": ((1.3, 0.33), (2.5, 0.15)),
    "P_scale": 0.23,  # P = 0.23 I4
    "epsilon": 0.98,
    "Gamma_scale": 8.5,  # Γ = 8.5 I20
    "c1": 0.73,
    "c2": 0.56,
    "c1_threshold": 0.2846,  # printed λN(P²)/(ε λ1(Q))
    "c2_threshold": 0.49,  # printed ε/2
    # q0(t) = [0.25 cos(0.6 π t), 0.375 sin(0.6 π t)] rad
    "leader": {
        "amp": (0.25, 0.375),
        "freq": (0.6 * np.pi, 0.6 * np.pi),
        "offset": (0.0, 0.0),
        "kind": ("cos", "sin"),
    },
    # [q_i(0), dq_i(0), Θhat_i(0)] for i = 1..4, printed order (2 + 2 + 5 per agent)
    "x0": np.array(
        [
            2.3895,
            2.8473,
            2.5136,
            0.3347,
            1.0456,
            0.7612,
            0.9899,
            2.8565,
            1.6351,
            2.1979,
            2.4572,
            0.5673,
            2.6287,
            0.3943,
            2.1863,
            2.1422,
            2.1089,
            0.4736,
            1.3482,
            1.5246,
            1.5854,
            2.5072,
            1.9976,
            2.3563,
            1.5875,
            2.7765,
            0.2867,
            1.6163,
            0.8886,
            1.4465,
            2.0176,
            0.6831,
            1.8029,
            1.0133,
            2.5664,
            0.4735,
        ]
    ),
    "x0_interval": (0.1, 1.5),  # printed "in (0.1, 1.5)" -- most printed values lie outside it
}

#: Fig. 8 caption: phase portraits for t in [2.25, 80] s; purple circles for t in [67.5, 80] s.
FIG8_WINDOWS = {"full": (2.25, 80.0), "late": (67.5, 80.0)}

#: What the paper leaves unspecified; each choice is documented and its influence is
#: measured by the check that uses it.
UNSPECIFIED = {
    "K3": "Example 1 gives no K3; Theorem 1's Φ does not contain K3.",
    "horizon": "Figs. 2-4 and 6-7 print no time axis range in the text.",
    "sampling": "The paper does not say how the discontinuous laws were integrated.",
}


def example_arm_parameters(example: dict) -> list[dict[str, float]]:
    """Physical parameters of each agent of an example, under the paper's assumptions.

    Returns one dictionary per agent ``i = 1..N`` with keys ``m1, m2, l1, l2, lc1,
    lc2, J1, J2, g``: ``lc = l / 2`` and ``J = m lc² / 3`` (Sect. 4, Example 1).
    """
    out = []
    for i in range(1, example["N"] + 1):
        m = [a + b * i for a, b in example["mass_law"]]
        length = [a + b * i for a, b in example["length_law"]]
        lc = [x / 2 for x in length]
        J = [mk * ck**2 / 3 for mk, ck in zip(m, lc, strict=True)]
        d = {"g": example["g"]}
        for k in range(2):
            d[f"m{k + 1}"] = m[k]
            d[f"l{k + 1}"] = length[k]
            d[f"lc{k + 1}"] = lc[k]
            d[f"J{k + 1}"] = J[k]
        out.append(d)
    return out
