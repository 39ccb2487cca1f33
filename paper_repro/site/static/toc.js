/* The sidebar table of contents: the page's h2 and h3 headings, linked; plain JavaScript,
   works offline.  A heading without an id gets one from its text; a page with fewer than two
   headings hides the sidebar. */
(function () {
  "use strict";

  function slug(text) {
    return "toc-" + text.toLowerCase().replace(/[^a-z0-9]+/g, "-").replace(/^-|-$/g, "");
  }

  function init() {
    var list = document.getElementById("toc-list");
    var aside = list && list.closest("aside");
    var main = document.querySelector("main.content");
    if (!list || !main) { return; }
    var heads = Array.prototype.slice.call(main.querySelectorAll("h2, h3"));
    var used = {};
    heads.forEach(function (h) {
      if (!h.id) {
        var base = slug(h.textContent), id = base, k = 2;
        while (document.getElementById(id) || used[id]) { id = base + "-" + k; k += 1; }
        h.id = id;
      }
      used[h.id] = true;
      var li = document.createElement("li");
      li.className = "toc-" + h.tagName.toLowerCase();
      var a = document.createElement("a");
      a.href = "#" + h.id;
      a.textContent = h.textContent.trim();
      li.appendChild(a);
      list.appendChild(li);
    });
    if (heads.length < 2 && aside) { aside.hidden = true; }
  }

  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", init);
  } else {
    init();
  }
}());
