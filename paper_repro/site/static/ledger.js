/* Status filter and text search of the ledger page; plain JavaScript, works offline.
   Every claim is an <article class="claim" data-status=... data-search=...>; a claim is shown
   when its status matches the filter and every word of the search occurs in its data-search
   text (id, paper ref, statement, quote, reason, notes, evidence).  ledger.html?status=refuted
   and ?q=words preset the controls (links of the summary page). */
(function () {
  "use strict";

  function init() {
    var filter = document.getElementById("status-filter");
    var search = document.getElementById("search");
    var count = document.getElementById("shown-count");
    var none = document.getElementById("no-match");
    if (!filter || !search) { return; }
    var claims = Array.prototype.slice.call(document.querySelectorAll("article.claim"));
    var sections = Array.prototype.slice.call(document.querySelectorAll("section.ledger-section"));

    function apply() {
      var status = filter.value;
      var words = search.value.toLowerCase().split(/\s+/).filter(function (w) { return w; });
      var shown = 0;
      claims.forEach(function (c) {
        var ok = status === "all" || c.getAttribute("data-status") === status;
        if (ok && words.length) {
          var hay = c.getAttribute("data-search");
          ok = words.every(function (w) { return hay.indexOf(w) !== -1; });
        }
        c.hidden = !ok;
        if (ok) { shown += 1; }
      });
      sections.forEach(function (s) {
        s.hidden = !s.querySelector("article.claim:not([hidden])");
      });
      count.textContent = String(shown);
      if (none) { none.hidden = shown !== 0; }
    }

    var params = new URLSearchParams(window.location.search);
    var preset = params.get("status");
    if (preset && Array.prototype.some.call(filter.options, function (o) { return o.value === preset; })) {
      filter.value = preset;
    }
    if (params.get("q")) { search.value = params.get("q"); }
    filter.addEventListener("change", apply);
    search.addEventListener("input", apply);
    apply();
  }

  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", init);
  } else {
    init();
  }
}());
