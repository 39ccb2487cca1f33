"""A small synthetic repository for the site tests: every optional ledger field, one notebook,
one figure — so the rendering of fields the real ledger may not have yet is tested too."""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import nbformat

CLAIMS = [
    {
        "id": "q-thm1",
        "paper_ref": "Sect. 3.1, Theorem 1",
        "statement": "All followers track the leader.",
        "status": "reproduced_with_correction",
        "paper_value": r"\Phi > 0",
        "reproduced_value": {"lambda_min": 0.0061},
        "readings": [{"name": "agent-major", "value": 0.0039, "status": "refuted"}],
        "evidence": [
            "tests/test_lmi.py::test_x",
            "notebooks/01_demo.ipynb#cell-b",
            "notebooks/01_demo.ipynb#2",
            "figures/fig1_demo.png",
        ],
        "notes": "Holds after the sign fix. Second sentence.",
        "quote": r"if there exist $K_1 > 0$ such that $\Phi > 0$, then \(q_i \to q_0\)",
        "scope": {"kind": "corrected", "detail": "with the proven sign correction"},
        "reason": "Holds once the sign of eq. (8) is corrected.",
    },
    {
        "id": "q-abstract",
        "paper_ref": "Sect. 3.1, Remark 2 (and the abstract)",
        "section": "Abstract",
        "statement": "Law (3) removes chattering.",
        "status": "refuted",
        "evidence": ["notebooks/01_demo.ipynb#no-such-cell"],
        "notes": "Sect. 4 shows it, e.g. in Fig. 1. The rest.",
        "quote": ["first $x^2$ sentence", "second $$\\dot V \\le 0$$ sentence"],
    },
    {
        "id": "q-ex2",
        "paper_ref": "Fig. 1 of Sect. 4",
        "section": "Sect. 4, Example 2",
        "statement": "Example 2 tracks.",
        "status": "reproduced",
        "custom_field": [1, 2],
    },
    {
        "id": "q-custom",
        "paper_ref": "Appendix",
        "section": "Appendix A (not in the paper)",
        "statement": "A claim of a group of its own.",
        "status": "not_checkable",
    },
]

LEDGER = {
    "claims": CLAIMS,
    "environment": {"python": "3.11.0"},
    "choices": [
        {"id": "k3", "choice": "K3 = 0.5 I", "why": "K3 is not printed; $K_3 > 0$ is required."},
        "The sampling period is 1 ms.",
    ],
    "not_checkable_sentences": [
        {"sentence": "The method is efficient.", "paper_ref": "Sect. 5", "why": "no measure"}
    ],
}


def _png(width: int = 4, height: int = 3) -> bytes:
    """A valid RGB PNG (grey), without any imaging library."""
    raw = b"".join(b"\x00" + b"\x80\x80\x80" * width for _ in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(raw))
        + (chunk(b"IEND", b""))
    )


def make_repo(root: Path) -> Path:
    """Write the synthetic ledger, notebook and figure under ``root`` and return it."""
    (root / "figures").mkdir(parents=True)
    (root / "notebooks").mkdir()
    (root / "paper_repro" / "figures").mkdir(parents=True)
    (root / "figures" / "claims.json").write_text(json.dumps(LEDGER, indent=1), encoding="utf-8")
    (root / "figures" / "fig1_demo.png").write_bytes(_png())
    (root / "figures" / "fig1_demo.csv").write_text("t,x\n0,1\n", encoding="utf-8")
    (root / "paper_repro" / "figures" / "fig1_demo.py").write_text(
        '"""Fig. 1: "A demo caption with $q_0(t)$".\n\nData: ``fig1_demo.csv``.\n"""\n\nX = 1\n',
        encoding="utf-8",
    )
    nb = nbformat.v4.new_notebook()
    md = nbformat.v4.new_markdown_cell(
        "# Demo notebook\n\nInline $\\alpha$ and display $$\\beta$$."
    )
    md.id = "cell-a"
    code = nbformat.v4.new_code_cell("x = 1\nx", execution_count=1)
    code.id = "cell-b"
    code.outputs = [
        nbformat.v4.new_output(
            "execute_result",
            data={"text/plain": "1", "text/latex": "$\\displaystyle x = 1$"},
            execution_count=1,
        )
    ]
    tail = nbformat.v4.new_markdown_cell("See [the other](01_demo.ipynb).")
    tail.id = "cell-c"
    nb.cells = [md, code, tail]
    nbformat.write(nb, root / "notebooks" / "01_demo.ipynb")
    return root
