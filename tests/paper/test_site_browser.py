"""The report site in a real browser: headless Chromium driven by selenium.

Needs Debian's ``chromium`` and ``chromium-driver`` packages (``apt-get install -y chromium
chromium-driver``; ``.ci/run`` installs them) and ``selenium`` (the ``test`` extra).  Without
them these tests are skipped with that message — unless ``LAGPROOF_REQUIRE_BROWSER=1`` (set by
``.ci/run``), when a missing browser is an error, so CI cannot pass without running them.

Every page is opened from disk (``file://``), once, and checked for console errors, failed or
outside requests (the machine has no network, so any outside request fails and is caught in
the browser's own performance log), images that did not load, MathJax errors and math left
untypeset; the ledger's status filter and search are exercised; a few pages are also served
by ``python -m http.server``'s handler on 127.0.0.1.  Screenshots go to ``test-artifacts/site/``
(git-ignored).
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import json
import os
import shutil
import tempfile
import threading
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

from paper_repro import FIGURES, ROOT
from paper_repro.ledger import STATUSES
from paper_repro.site import build_site, generated_pages
from tests.paper._site_data import make_repo

# a real browser takes ~30 s: part of the full (CI) run, not of the fast loop
pytestmark = [pytest.mark.browser, pytest.mark.slow]

ARTIFACTS = ROOT / "test-artifacts" / "site"
CHROMIUM = os.environ.get("LAGPROOF_CHROMIUM") or shutil.which("chromium")
CHROMEDRIVER = os.environ.get("LAGPROOF_CHROMEDRIVER") or shutil.which("chromedriver")
INSTALL = "apt-get install -y chromium chromium-driver"
LEDGER = json.loads((FIGURES / "claims.json").read_text(encoding="utf-8"))

#: The flags of every run: no GPU, no QUIC, none of Chromium's own background traffic.
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    "--window-size=1280,1600",
)


def _missing() -> str | None:
    if not (
        CHROMIUM and Path(CHROMIUM).is_file() and CHROMEDRIVER and Path(CHROMEDRIVER).is_file()
    ):
        return f"chromium/chromedriver not installed: {INSTALL}"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium not installed: pip install -c constraints.txt -e '.[test]'"
    return None


@pytest.fixture(scope="module")
def driver():
    reason = _missing()
    if reason:
        if os.environ.get("LAGPROOF_REQUIRE_BROWSER") == "1":
            pytest.fail(f"browser tests required (LAGPROOF_REQUIRE_BROWSER=1) but {reason}")
        pytest.skip(reason)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="lagproof-chromium-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in (*FLAGS, f"--user-data-dir={profile}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    # explicit driver and browser paths: selenium-manager is never asked to download anything
    drv = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    drv.set_page_load_timeout(60)
    drv.set_script_timeout(60)
    try:
        drv.get("about:blank")
        _drain(drv)  # the browser's own start-up traffic is not the site's
        yield drv
    finally:
        drv.quit()
        shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def site(tmp_path_factory, driver) -> Path:
    out = tmp_path_factory.mktemp("browser-site") / "site"
    build_site(out)
    return out


def _drain(drv) -> tuple[list[dict], list[dict]]:
    return drv.get_log("browser"), drv.get_log("performance")


_WAIT_MATHJAX = """
const done = arguments[arguments.length - 1];
if (!window.MathJax || !MathJax.startup || !MathJax.startup.promise) { done("no MathJax"); return; }
MathJax.startup.promise.then(() => done("ok"), (e) => done("MathJax failed: " + e));
"""

_INSPECT = r"""
const skip = new Set(["SCRIPT", "STYLE", "PRE", "CODE", "TEXTAREA", "NOSCRIPT", "MJX-CONTAINER"]);
const unrendered = [];
const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
while (walker.nextNode()) {
  const node = walker.currentNode;
  let skipped = false;
  for (let e = node.parentElement; e; e = e.parentElement) {
    if (skip.has(e.tagName)) { skipped = true; break; }
  }
  if (skipped) continue;
  const t = node.textContent;
  // delimiters MathJax left, or any TeX command shown as text (\xi, \otimes, \dot{q})
  if (/\$[^$\s][^$]*\$/.test(t) || /\$\$/.test(t) || t.includes("\\(") || t.includes("\\[")
      || /\\[A-Za-z]{2,}/.test(t)) {
    unrendered.push(t.trim().slice(0, 160));
  }
}
const images = Array.from(document.images).map(
  (img) => ({src: img.src.slice(0, 120), ok: img.complete && img.naturalWidth > 0}));
const links = Array.from(document.querySelectorAll("a[href]")).map((a) => a.href);
const ids = Array.from(document.querySelectorAll("[id]")).map((e) => e.id);
return {
  unrendered: unrendered,
  images: images,
  links: links,
  ids: ids,
  merrors: document.querySelectorAll("mjx-merror").length,
  math: document.querySelectorAll("mjx-container").length,
};
"""


def _requests(perf: list[dict]) -> tuple[list[str], list[str]]:
    """URLs requested and failures (``Network.loadingFailed``, HTTP status >= 400)."""
    urls, failed = [], []
    for entry in perf:
        msg = json.loads(entry["message"])["message"]
        params = msg.get("params", {})
        if msg["method"] == "Network.requestWillBeSent":
            urls.append(params["request"]["url"])
        elif msg["method"] == "Network.loadingFailed":
            failed.append(f"{params.get('errorText')} ({params.get('type')})")
        elif msg["method"] == "Network.responseReceived":
            status = params["response"].get("status", 0)
            if status >= 400:
                failed.append(f"HTTP {status}: {params['response']['url']}")
    return urls, failed


def _open(drv, url: str) -> dict:
    drv.get("about:blank")  # a fresh document even when only the #fragment changes
    _drain(drv)
    drv.get(url)
    state = drv.execute_async_script(_WAIT_MATHJAX)
    info = drv.execute_script(_INSPECT)
    console, perf = _drain(drv)
    urls, failed = _requests(perf)
    info.update(
        mathjax=state,
        console=[f"{e['level']}: {e['message']}" for e in console if e["level"] == "SEVERE"],
        urls=urls,
        failed=failed,
    )
    return info


@pytest.fixture(scope="module")
def visited(driver, site) -> dict[str, dict]:
    """Every generated page opened once from disk, with what the browser reported."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    out = {}
    for page in generated_pages():
        out[page] = _open(driver, (site / page).as_uri())
        if page == "index.html":
            driver.save_screenshot(str(ARTIFACTS / "summary.png"))
        if page == "ledger.html":
            driver.save_screenshot(str(ARTIFACTS / "ledger.png"))
    return out


def test_every_page_opens_without_console_errors_or_failed_requests(visited):
    assert set(visited) == set(generated_pages())
    problems = {
        page: {"console": r["console"], "failed": r["failed"]}
        for page, r in visited.items()
        if r["console"] or r["failed"]
    }
    assert problems == {}


def test_nothing_is_requested_from_outside(visited):
    outside = {
        page: [u for u in r["urls"] if not u.startswith(("file:", "data:"))]
        for page, r in visited.items()
    }
    assert {p: u for p, u in outside.items() if u} == {}
    # and the site does request its own files (the log is read, not empty by accident)
    index_urls = visited["index.html"]["urls"]
    assert any(u.endswith("/_static/mathjax/tex-svg-full.js") for u in index_urls)


def test_every_image_loaded(visited):
    broken = {p: [i["src"] for i in r["images"] if not i["ok"]] for p, r in visited.items()}
    assert {p: b for p, b in broken.items() if b} == {}
    assert sum(len(r["images"]) for r in visited.values()) > 0


def test_math_is_typeset_everywhere(visited):
    assert {p: r["mathjax"] for p, r in visited.items() if r["mathjax"] != "ok"} == {}
    assert {p: r["merrors"] for p, r in visited.items() if r["merrors"]} == {}
    assert {p: r["unrendered"] for p, r in visited.items() if r["unrendered"]} == {}
    # the proof notebooks and the ledger do contain typeset formulas
    assert visited["ledger.html"]["math"] > 0
    assert visited["notebook-03_theorem1_proof.html"]["math"] > 0


def test_every_internal_link_resolves(visited, site):
    ids = {page: set(r["ids"]) for page, r in visited.items()}
    broken = []
    for page, r in visited.items():
        for href in r["links"]:
            parts = urlsplit(href)
            if parts.scheme != "file":
                continue  # a link to a web page (none loads by itself)
            path = Path(unquote(parts.path))
            if not path.is_file():
                broken.append(f"{page}: {href}")
                continue
            rel = path.relative_to(site).as_posix()
            if parts.fragment and rel in ids:
                frag = parts.fragment
                if frag not in ids[rel] and unquote(frag) not in ids[rel]:
                    broken.append(f"{page}: {href} (no anchor)")
    assert broken == []


def _count_shown(drv) -> int:
    return drv.execute_script(
        "return Array.from(document.querySelectorAll('article.claim'))"
        ".filter(c => c.offsetParent !== null).length;"
    )


def test_status_filter_shows_exactly_the_claims_with_that_status(driver, site, visited):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    _open(driver, (site / "ledger.html").as_uri())
    select = Select(driver.find_element(By.ID, "status-filter"))
    claims = LEDGER["claims"]
    for status in STATUSES:
        select.select_by_value(status)
        expected = sum(c["status"] == status for c in claims)
        assert _count_shown(driver) == expected, status
        assert driver.find_element(By.ID, "shown-count").text == str(expected)
        shown = driver.execute_script(
            "return Array.from(document.querySelectorAll('article.claim'))"
            ".filter(c => c.offsetParent !== null).map(c => c.dataset.status);"
        )
        assert set(shown) <= {status}
        if status == "refuted":
            driver.save_screenshot(str(ARTIFACTS / "ledger-refuted.png"))
    select.select_by_value("all")
    assert _count_shown(driver) == len(claims)


def test_summary_count_links_preset_the_filter(driver, site, visited):
    claims = LEDGER["claims"]
    present = [s for s in STATUSES if any(c["status"] == s for c in claims)]
    # a status link of the summary page, followed as a reviewer would (the filter itself is
    # checked for every status above)
    for status in present[-1:]:
        _open(driver, (site / "index.html").as_uri())
        from selenium.webdriver.common.by import By

        driver.find_element(By.CSS_SELECTOR, f'a[href="ledger.html?status={status}"]').click()
        driver.execute_async_script(_WAIT_MATHJAX)
        assert _count_shown(driver) == sum(c["status"] == status for c in claims), status


def test_search_finds_a_claim_by_its_id(driver, site, visited):
    from selenium.webdriver.common.by import By

    claims = LEDGER["claims"]
    refuted = next((c for c in claims if c["status"] == "refuted"), claims[0])
    _open(driver, (site / "ledger.html").as_uri())
    box = driver.find_element(By.ID, "search")
    for claim in (claims[0], refuted, claims[-1]):
        box.clear()
        box.send_keys(claim["id"])
        shown = driver.execute_script(
            "return Array.from(document.querySelectorAll('article.claim'))"
            ".filter(c => c.offsetParent !== null).map(c => c.dataset.id);"
        )
        assert claim["id"] in shown
        # every claim still shown mentions the id (in its text or evidence): none by chance
        mentions = [c["id"] for c in claims if claim["id"] in json.dumps(c, ensure_ascii=False)]
        assert set(shown) <= set(mentions), claim["id"]
        assert len(shown) < len(claims)
    box.clear()
    box.send_keys("no claim says this xyzzy")
    assert _count_shown(driver) == 0
    assert driver.find_element(By.ID, "no-match").is_displayed()


def test_site_wide_search_finds_claims_and_figures_from_any_page(driver, site, visited):
    from selenium.webdriver.common.by import By

    claim = next((c for c in LEDGER["claims"] if c["status"] == "refuted"), LEDGER["claims"][0])
    for page in ("index.html", "fig1.html", "paper.html"):
        _open(driver, (site / page).as_uri())
        box = driver.find_element(By.ID, "site-search-input")
        box.clear()
        box.send_keys(claim["id"])
        hrefs = driver.execute_script(
            "return Array.from(document.querySelectorAll('#site-search-results a'))"
            ".map(a => a.getAttribute('href'));"
        )
        assert f"ledger.html#claim-{claim['id']}" in hrefs, page
    box.clear()
    box.send_keys("fig. 8")
    hrefs = driver.execute_script(
        "return Array.from(document.querySelectorAll('#site-search-results a'))"
        ".map(a => a.getAttribute('href'));"
    )
    assert "fig8.html" in hrefs
    box.clear()
    box.send_keys("no page says xyzzy")
    assert driver.find_element(By.CSS_SELECTOR, "#site-search-results .search-none").is_displayed()


def test_sidebar_table_of_contents_links_the_page_headings(driver, site, visited):
    _open(driver, (site / "ledger.html").as_uri())
    toc = driver.execute_script(
        "return Array.from(document.querySelectorAll('#toc-list a')).map(a => a.hash.slice(1));"
    )
    heads = driver.execute_script(
        "return Array.from(document.querySelectorAll('main h2, main h3')).map(h => h.id);"
    )
    assert len(toc) >= 5 and toc == heads and all(heads)


def test_anchored_claim_and_notebook_screenshots(driver, site, visited):
    """Pictures for a reviewer (and for checking by eye): a proof step's math, a notebook."""
    proof = next((c["id"] for c in LEDGER["claims"] if c["id"].startswith("thm1-eq8")), None)
    if proof:
        _open(driver, (site / "ledger.html").as_uri() + f"#claim-{proof}")
        driver.save_screenshot(str(ARTIFACTS / "ledger-proof-step.png"))
    r = _open(driver, (site / "notebook-03_theorem1_proof.html").as_uri())
    driver.save_screenshot(str(ARTIFACTS / "notebook-03.png"))
    assert r["failed"] == [] and r["console"] == []


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # the stdlib's signature
        pass


@contextlib.contextmanager
def _serve(folder: Path):
    """``python -m http.server``'s handler on 127.0.0.1 (an ephemeral port), in a thread."""
    handler = functools.partial(_QuietHandler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


def test_pages_work_under_http_server(driver, site, visited):
    with _serve(site) as base:
        for page in ("index.html", "ledger.html", "notebook-05_example1_simulation.html"):
            r = _open(driver, f"{base}/{page}")
            assert r["console"] == [] and r["failed"] == [], page
            assert r["mathjax"] == "ok" and r["merrors"] == 0, page
            assert all(i["ok"] for i in r["images"]), page
            outside = [u for u in r["urls"] if not u.startswith((base, "data:"))]
            assert outside == [], page


def test_optional_ledger_fields_render_in_the_browser(driver, tmp_path):
    """Quotes with math, choices, a notebook with math and a cell link (synthetic ledger)."""
    root = make_repo(tmp_path / "repo")
    out = tmp_path / "site"
    build_site(out, root=root)
    for page in generated_pages(root):
        r = _open(driver, (out / page).as_uri())
        assert r["console"] == [] and r["failed"] == [], page
        assert r["mathjax"] == "ok" and r["merrors"] == 0 and r["unrendered"] == [], page
        assert all(i["ok"] for i in r["images"]), page
        if page in ("ledger.html", "choices.html", "notebook-01_demo.html", "fig1.html"):
            assert r["math"] > 0, page  # the quotes, the choice's $K_3 > 0$, the caption
    _open(driver, (out / "ledger.html").as_uri())
    quotes = driver.execute_script(
        "return Array.from(document.querySelectorAll('#claim-q-thm1 blockquote.quote'))"
        ".map(q => q.querySelectorAll('mjx-container').length);"
    )
    assert quotes == [3]  # the quote's three formulas are typeset
