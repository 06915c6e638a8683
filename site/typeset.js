// The site's equations, typeset when the site is built (node site/typeset.js
// PAGE.html ...; site/conf.py runs it once Sphinx has written the pages).
//
// Sphinx leaves each equation as TeX in <span class="math ..."> \( ... \)
// (inline) or <div class="math ..."> \[ ... \] (display), for MathJax to
// typeset in the reader's browser. There, page 02 (75 equations) took
// 1.15-1.73 s to its load event; typeset here, 0.61-0.81 s (quiet; beside
// two busy cores, best of 3 loads, 1.82-2.19 s and 1.03-1.43 s; 2026-12-25;
// CI's budget is 2 s). Here MathJax 3 (site/package-lock.json) typesets each one
// into the page as SVG, with its MathML beside it for screen readers
// (assistive MathML, as the browser's MathJax adds), and the page loads no
// MathJax at all. Any TeX error stops the build, naming the page and the TeX.
"use strict";

const fs = require("fs");

const MATH = /<(span|div) class="math notranslate nohighlight">([\s\S]*?)<\/\1>/g;
const DELIMITERS = { span: ["\\(", "\\)"], div: ["\\[", "\\]"] };
// Sphinx's own MathJax tags (its configuration, then the script), which go.
const SCRIPTS = [
  /<script>window\.MathJax = [^<]*<\/script>\s*/g,
  /<script defer="defer" src="_static\/mathjax\/[^"]*"><\/script>\s*/g,
];
const ENTITIES = { "&amp;": "&", "&lt;": "<", "&gt;": ">", "&quot;": '"', "&#39;": "'" };

function unescapeHtml(text) {
  return text.replace(/&(amp|lt|gt|quot|#39);/g, (entity) => ENTITIES[entity]);
}

// The TeX between an equation's delimiters; amsmath's environments
// (\begin{align} ...) come without them and are display equations as they are.
function texOf(kind, inner) {
  const tex = unescapeHtml(inner).trim();
  const [open, close] = DELIMITERS[kind];
  if (tex.startsWith(open) && tex.endsWith(close)) {
    return tex.slice(open.length, tex.length - close.length);
  }
  if (kind === "div" && tex.startsWith("\\begin{")) {
    return tex;
  }
  throw new Error(`an equation without its delimiters ${open} ${close}: ${tex}`);
}

function typesetPage(MathJax, path, stylesheet) {
  const html = fs.readFileSync(path, "utf8");
  let count = 0;
  let page = html.replace(MATH, (whole, kind, inner) => {
    const tex = texOf(kind, inner);
    let node;
    try {
      node = MathJax.tex2svg(tex, { display: kind === "div" });
    } catch (error) {
      throw new Error(`${path}: TeX error in ${JSON.stringify(tex)}: ${error.message}`);
    }
    count += 1;
    const svg = MathJax.startup.adaptor.outerHTML(node);
    return `<${kind} class="math notranslate nohighlight">${svg}</${kind}>`;
  });
  const marked = (html.match(/class="math[ "]/g) || []).length;
  if (marked !== count) {
    throw new Error(`${path}: ${marked} equations marked, ${count} typeset: a new form of math tag?`);
  }
  for (const script of SCRIPTS) {
    page = page.replace(script, "");
  }
  if (count > 0) {
    // The glyphs, drawn once in a hidden <svg> that every equation's <use> names.
    const fontCache = MathJax.startup.output.fontCache;
    const glyphs = MathJax.startup.adaptor.outerHTML(fontCache.getCache());
    fontCache.clearCache();
    page = page.replace("</head>", `${stylesheet}\n</head>`);
    page = page.replace(/<body[^>]*>/, (body) => `${body}\n${glyphs}`);
  }
  if (/_static\/mathjax\//.test(page) || /window\.MathJax/.test(page)) {
    throw new Error(`${path}: a MathJax script is left in the page`);
  }
  fs.writeFileSync(path, page);
  return count;
}

async function main(paths) {
  if (paths.length === 0) {
    console.error("usage: node site/typeset.js PAGE.html ...");
    process.exit(2);
  }
  const MathJax = await require("mathjax").init({
    loader: {
      load: ["input/tex-full", "output/svg", "adaptors/liteDOM", "a11y/assistive-mml"],
      versionWarnings: false,
    },
    tex: {
      // An unknown macro is an error too, not red text on the page.
      packages: { "[-]": ["noundefined"] },
      // A TeX error is the build's error, not a red box on the page.
      formatError: (jax, error) => {
        throw error;
      },
    },
    // Each glyph once per page (see typesetPage), named by the equations.
    svg: { fontCache: "global" },
    startup: { typeset: false },
  });
  const stylesheet = MathJax.startup.adaptor.outerHTML(MathJax.svgStylesheet());
  let total = 0;
  for (const path of paths) {
    total += typesetPage(MathJax, path, stylesheet);
  }
  console.log(`typeset ${total} equations in ${paths.length} pages`);
}

main(process.argv.slice(2)).catch((error) => {
  console.error(error.message);
  process.exit(1);
});
