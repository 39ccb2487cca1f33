/* Site-wide search of the report; plain JavaScript, works offline (no fetch: the index is a
   script, _static/search-index.js, that sets window.LAGPROOF_SEARCH).  An entry matches when
   every word typed occurs in its text (claim id, statement, quotes, reason, notes, evidence;
   errata; figure captions; notebook titles; choices).  Up to 20 results, claims first. */
(function () {
  "use strict";
  var LIMIT = 20;
  var ORDER = {claim: 0, erratum: 1, figure: 2, notebook: 3, choice: 4};

  function init() {
    var input = document.getElementById("site-search-input");
    var list = document.getElementById("site-search-results");
    var index = window.LAGPROOF_SEARCH || [];
    if (!input || !list) { return; }

    function show() {
      var words = input.value.toLowerCase().split(/\s+/).filter(function (w) { return w; });
      list.textContent = "";
      if (!words.length) { list.hidden = true; return; }
      var hits = index.filter(function (e) {
        return words.every(function (w) { return e.text.indexOf(w) !== -1; });
      });
      hits.sort(function (a, b) { return (ORDER[a.kind] || 9) - (ORDER[b.kind] || 9); });
      hits.slice(0, LIMIT).forEach(function (e) {
        var li = document.createElement("li");
        var a = document.createElement("a");
        a.href = e.href;
        a.textContent = e.title;
        var kind = document.createElement("span");
        kind.className = "search-kind";
        kind.textContent = e.kind;
        li.appendChild(kind);
        li.appendChild(a);
        list.appendChild(li);
      });
      if (!hits.length) {
        var none = document.createElement("li");
        none.className = "search-none";
        none.textContent = "no match";
        list.appendChild(none);
      } else if (hits.length > LIMIT) {
        var more = document.createElement("li");
        more.className = "search-none";
        more.textContent = (hits.length - LIMIT) + " more: add a word";
        list.appendChild(more);
      }
      list.hidden = false;
    }

    input.addEventListener("input", show);
    input.addEventListener("keydown", function (ev) {
      if (ev.key === "Escape") { input.value = ""; show(); }
      if (ev.key === "Enter") {
        var first = list.querySelector("a");
        if (first) { window.location.href = first.href; }
      }
    });
  }

  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", init);
  } else {
    init();
  }
}());
