// Inline maths wider than its line scrolls inside the line; the rest is never clipped.
//
// The theme clips every inline formula at the text column (pydata-sphinx-theme:
// span.math {max-width: 100%; overflow: hidden}), so a long one lost its end, often
// its result, with no way to see it.  A scroll box on every formula is no cure: MathJax's
// glyphs overhang their boxes by a few pixels, and single letters grew scrollbars.  So
// only a formula wider than the block it sits in is marked `math-wide` (course.css makes
// it scroll); tests/browser/test_overflow.py measures both widths.
(() => {
  const BLOCK = "p, li, dd, dt, td, th, blockquote, figcaption, div, section, article";
  const mark = () => {
    for (const s of document.querySelectorAll("span.math")) {
      const m = s.querySelector("mjx-container");
      const block = s.parentElement && s.parentElement.closest(BLOCK);
      if (!m || !block || !block.clientWidth) continue;   // hidden (a closed dropdown): later
      s.classList.toggle("math-wide", m.getBoundingClientRect().width > block.clientWidth);
    }
    document.documentElement.dataset.mathMeasured = "yes";
  };
  const later = () => requestAnimationFrame(mark);
  let tries = 0;
  const whenTypeset = () => {               // MathJax loads after this script
    const mj = window.MathJax;
    if (!document.querySelector("span.math, div.math")) later();   // a page with no maths
    else if (mj && mj.startup && mj.startup.promise) mj.startup.promise.then(later);
    else if (++tries < 300) setTimeout(whenTypeset, 100);
    else later();
  };
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", whenTypeset);
  else whenTypeset();
  window.addEventListener("resize", later);
  document.addEventListener("toggle", later, true);   // a <details> dropdown opened
  document.addEventListener("click", later, true);    // the theme's dropdown buttons
})();
