/* MathJax 3 configuration for the offline site (read before tex-svg-full.js loads).
   SVG output draws glyphs as paths, so no web font is fetched; every TeX package is built
   into tex-svg-full.js, so nothing is loaded on demand. */
window.MathJax = {
  tex: {
    inlineMath: [["$", "$"], ["\\(", "\\)"]],
    displayMath: [["$$", "$$"], ["\\[", "\\]"]],
    processEscapes: true,
    processEnvironments: true
  },
  svg: { fontCache: "global" },
  options: {
    skipHtmlTags: ["script", "noscript", "style", "textarea", "pre", "code"],
    ignoreHtmlClass: "tex2jax_ignore",
    processHtmlClass: "tex2jax_process",
    enableMenu: false
  },
  startup: { typeset: true }
};
