"""Command line: ``python -m paper_repro [claims [--json] [--only MOD ...] | figN ... | site]``.

``site [--out DIR]`` builds only the report site from the committed ledger, figures and notebooks.

Without arguments: regenerate every figure, write ``figures/claims.json`` and
``figures/CLAIMS.md``, then build the report site (``site/``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from paper_repro import FIGURES
from paper_repro.figures import figure_modules
from paper_repro.ledger import collect_claims, ledger_dict, write_ledger


def main(argv: list[str] | None = None) -> int:
    figs = figure_modules()
    parser = argparse.ArgumentParser(prog="python -m paper_repro", description=__doc__)
    parser.add_argument(
        "targets",
        nargs="*",
        help=f"'claims', 'site' or figures ({', '.join(figs) or 'none yet'}); default: everything",
    )
    parser.add_argument("--json", action="store_true", help="with 'claims': print JSON to stdout")
    parser.add_argument("--only", nargs="+", metavar="MODULE", help="with 'claims': check modules")
    parser.add_argument(
        "--out", type=Path, metavar="DIR", help="with 'site': output folder (site/)"
    )
    args = parser.parse_args(argv)
    if args.targets == ["site"]:
        return _site(args.out)

    targets = args.targets or ["all"]
    unknown = [t for t in targets if t not in figs and t not in ("claims", "all", "site")]
    if unknown:
        parser.error(f"unknown target(s) {unknown}; choose from claims, {', '.join(figs)}")

    if targets == ["claims"]:
        claims = collect_claims(args.only, progress=not args.json)
        if args.json:
            json.dump(ledger_dict(claims), sys.stdout, indent=2)
            sys.stdout.write("\n")
        else:
            for path in write_ledger(claims, FIGURES):
                print(f"wrote {path.relative_to(FIGURES.parent)}")
        return 0

    names = list(figs) if "all" in targets else [t for t in targets if t in figs]
    from tqdm.auto import tqdm

    for name in tqdm(names, desc="figures", unit="fig"):
        for path in figs[name].make(FIGURES):
            tqdm.write(f"wrote {path.relative_to(FIGURES.parent)}")
    if "all" in targets or "claims" in targets:
        claims = collect_claims(args.only, progress=True)
        for path in write_ledger(claims, FIGURES):
            print(f"wrote {path.relative_to(FIGURES.parent)}")
        n_bad = sum(c.status in ("refuted", "not_reproduced") for c in claims)
        print(f"{len(claims)} claims; {n_bad} refuted or not reproduced (see figures/CLAIMS.md)")
    if "all" in targets or "site" in targets:
        _site(args.out)
    return 0


def _site(out: Path | None) -> int:
    """Build the offline report site (``python -m paper_repro site [--out DIR]``)."""
    from paper_repro.site import DEFAULT_OUT, build_site

    out = out if out is not None else DEFAULT_OUT
    paths = build_site(out)
    print(f"wrote the site: {len(paths)} files in {out} (open {out / 'index.html'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
