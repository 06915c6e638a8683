// A display equation a little wider than the text column is set a little
// smaller, down to MIN_SCALE of its size, so that it fits (MathJax 3 cannot
// break the line): at 1,400 px one of page 07's was cut off by a few letters.
// One still too wide scrolls sideways, and a keyboard user must be able to
// reach and scroll it (WCAG 2.1.1, axe's scrollable-region-focusable), so it
// gets a tab stop, as the theme gives code blocks and outputs. Checked once
// the page has loaded (its equations were typeset when the site was built,
// site/typeset.js), and again whenever the window is resized.
(() => {
  const MIN_SCALE = 0.8;
  const overflows = (math) => math.scrollWidth > math.clientWidth;
  const fit = (math) => {
    math.style.removeProperty("font-size"); // its own size, then measured
    const full = parseFloat(getComputedStyle(math).fontSize);
    const least = full * MIN_SCALE;
    // The width follows the font's x-height, in whole pixels: step down by at
    // least half a pixel at a time (at most 1 + full * (1 - MIN_SCALE) / 0.5 steps).
    let size = full;
    while (overflows(math) && size > least) {
      const scaled = (size * math.clientWidth) / math.scrollWidth;
      size = Math.max(least, Math.min(size - 0.5, scaled));
      math.style.fontSize = `${size}px`;
    }
    if (overflows(math)) math.style.removeProperty("font-size"); // it scrolls
    if (overflows(math)) {
      math.tabIndex = 0;
    } else {
      math.removeAttribute("tabindex");
    }
  };
  const updateTabStops = () => {
    document.querySelectorAll('mjx-container[display="true"]').forEach(fit);
  };
  let pending = null;
  window.addEventListener("resize", () => {
    clearTimeout(pending);
    pending = setTimeout(updateTabStops, 300);
  });
  window.addEventListener("load", updateTabStops);
})();

// The live explorers (site/explorer_grid.py): every setting of a small grid
// was trained, evaluated and drawn when the site was built. Each control is a
// native range input, select or checkbox; moving one finds its setting in the
// page's table and swaps the figure, its alt text and the status line. No
// kernel and no other host: the figures are files beside the page, and the
// ones a single key press can reach are loaded ahead, so a swap is immediate.
(() => {
  const loaded = new Map(); // figure URL -> a promise that it is decoded

  const preload = (url) => {
    if (!loaded.has(url)) {
      const image = new Image();
      image.src = url;
      loaded.set(url, image.decode().then(() => image, () => image));
    }
    return loaded.get(url);
  };

  const connect = (root) => {
    const table = JSON.parse(root.querySelector("script.rlcourse-live-grid").textContent);
    const figure = root.querySelector("img.rlcourse-live-figure");
    const summary = root.querySelector(".rlcourse-live-summary");
    const inputs = table.controls.map((c) => root.querySelector(`[data-control="${c.name}"]`));
    const sizes = table.controls.map((c) => c.texts.length);
    const url = (index) => `${table.folder}/${table.settings[index][0]}`;

    // The settings' grid is row-major: the last control varies fastest.
    const indexOf = (positions) => positions.reduce((index, p, i) => index * sizes[i] + p, 0);
    const positions = () => inputs.map((input, i) => {
      if (!input) return table.controls[i].start; // a fixed control
      if (input.type === "checkbox") return input.checked ? 1 : 0;
      return Number(input.value);
    });
    // Every setting one control's move away: the figures to have ready.
    const around = (current) => {
      current.forEach((_, i) => {
        for (let p = 0; p < sizes[i]; p += 1) {
          const next = current.slice();
          next[i] = p;
          preload(url(indexOf(next)));
        }
      });
    };

    let shown = 0; // the latest request wins
    const show = async () => {
      const current = positions();
      inputs.forEach((input, i) => { // the value as the page writes and speaks it
        if (input && input.type === "range") {
          const text = table.controls[i].texts[current[i]];
          input.setAttribute("aria-valuetext", text);
          const output = root.querySelector(`output[for="${input.id}"]`);
          if (output) output.textContent = text;
        }
      });
      const index = indexOf(current);
      const request = (shown += 1);
      await preload(url(index));
      if (request !== shown) return;
      const [, status, alt] = table.settings[index];
      figure.src = url(index);
      figure.alt = alt;
      summary.textContent = status;
      root.dataset.setting = String(index);
      around(current);
    };

    inputs.forEach((input) => {
      if (!input) return;
      input.addEventListener(input.type === "range" ? "input" : "change", show);
    });
    const first = positions(); // a browser may restore a control's old value
    root.dataset.setting = String(indexOf(table.controls.map((c) => c.start)));
    root.dataset.live = "ready";
    if (String(indexOf(first)) !== root.dataset.setting) show();
    // The neighbours' figures once the page itself has loaded.
    if (document.readyState === "complete") around(first);
    else window.addEventListener("load", () => around(positions()));
  };

  const start = () => document.querySelectorAll(".rlcourse-live-explorer").forEach(connect);
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", start);
  } else {
    start();
  }
})();
