"""The report site: the ledger, the errata, every figure and every notebook as offline static HTML.

``python -m paper_repro site [--out site/]`` writes it; open ``site/index.html`` from disk or
serve the folder with ``python -m http.server``.  Nothing is fetched from the network: the math
is typeset in the browser by the MathJax 3 copy shipped by the pinned ``django-static-mathjax``
package, the filter and search of the ledger are plain JavaScript shipped with the site.

Two builds from the same inputs give byte-identical files (no timestamps, sorted iteration,
ids taken from the ledger and the notebooks).  See :mod:`paper_repro.site.builder`.
"""

from paper_repro.site.builder import (
    DEFAULT_OUT,
    MANIFEST,
    SECTIONS,
    Section,
    build_site,
    compare_site,
    generated_pages,
    reason_of,
    render_site,
    section_of,
)

__all__ = [
    "DEFAULT_OUT",
    "MANIFEST",
    "SECTIONS",
    "Section",
    "build_site",
    "compare_site",
    "generated_pages",
    "reason_of",
    "render_site",
    "section_of",
]
