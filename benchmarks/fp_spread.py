"""Largest difference between two output folders of ``python -m paper_repro`` (per file).

Run the pipeline under two floating-point environments into two folders, e.g.::

    LAGPROOF_CACHE_DIR=/tmp/ca python -m paper_repro --outdir /tmp/a
    OPENBLAS_CORETYPE=Prescott OPENBLAS_NUM_THREADS=1 LAGPROOF_CACHE_DIR=/tmp/cb \\
        python -m paper_repro --outdir /tmp/b
    python benchmarks/fp_spread.py /tmp/a /tmp/b

and compare the printed spreads with the rules of :mod:`paper_repro.tolerances` (the
observed values quoted there come from this script).
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from pathlib import Path

from lagproof.tolerance import parse_number


def _csv_spread(a: str, b: str) -> tuple[float, float, int]:
    ra, rb = list(csv.reader(io.StringIO(a))), list(csv.reader(io.StringIO(b)))
    mabs = mrel = 0.0
    text = 0
    for x, y in zip(ra, rb, strict=False):
        for p, q in zip(x, y, strict=False):
            u, v = parse_number(p), parse_number(q)
            if u is None or v is None:
                text += p != q
            elif math.isfinite(u) and math.isfinite(v):
                d = abs(u - v)
                mabs = max(mabs, d)
                mrel = max(mrel, d / max(abs(u), 1e-300) if d else 0.0)
    return mabs, mrel, text


def _json_numbers(x, path=""):
    if isinstance(x, bool) or x is None or isinstance(x, str):
        yield path, x
    elif isinstance(x, int | float):
        yield path, float(x)
    elif isinstance(x, dict):
        for k, v in x.items():
            yield from _json_numbers(v, f"{path}/{k}")
    elif isinstance(x, list):
        for k, v in enumerate(x):
            yield from _json_numbers(v, f"{path}[{k}]")


def main(a: Path, b: Path) -> None:
    for f in sorted(a.iterdir()):
        g = b / f.name
        if not g.is_file() or f.suffix in (".png", ".pdf"):
            continue
        if f.suffix == ".csv":
            mabs, mrel, text = _csv_spread(f.read_text(), g.read_text())
            print(
                f"{f.name}: max |diff| {mabs:.3g}, max rel {mrel:.3g}, text cells differing {text}"
            )
        elif f.name == "claims.json":
            da = dict(
                _json_numbers(
                    {k: v for k, v in json.loads(f.read_text()).items() if k != "environment"}
                )
            )
            db = dict(
                _json_numbers(
                    {k: v for k, v in json.loads(g.read_text()).items() if k != "environment"}
                )
            )
            worst = []
            for k in sorted(set(da) | set(db)):
                u, v = da.get(k), db.get(k)
                if u != v:
                    if isinstance(u, float) and isinstance(v, float):
                        worst.append((abs(u - v) / max(abs(u), 1e-300), k, u, v))
                    else:
                        worst.append((math.inf, k, u, v))
            worst.sort(key=lambda w: -w[0])
            print(f"claims.json: {len(worst)} values differ")
            for w in worst[:15]:
                print("   ", w[1], repr(w[2])[:80], repr(w[3])[:80], f"rel {w[0]:.3g}")
        else:
            print(f"{f.name}: {'identical' if f.read_bytes() == g.read_bytes() else 'differs'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
