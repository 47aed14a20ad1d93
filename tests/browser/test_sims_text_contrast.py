"""Every simulation's SVG text is readable: its own colour, on what is painted behind it.

axe-core does not judge SVG text, so this test does, from the rendered page: for each
``<svg> <text>`` of a mounted simulation, the computed fill, and the colour behind the
centre of its box -- the filled shapes under that point, blended by their opacity, over
the nearest opaque HTML background.  WCAG 2.1 AA: 4.5:1, or 3:1 for large text (24 px,
or 18.66 px bold).

A ``fill`` the simulation gives a text element must be the colour it is drawn in (the
shared stylesheet once forced every SVG text to ``currentColor``: legends lost their
colour key and the decision tree's chosen leaf was dark text on dark blue).
"""

from __future__ import annotations

import pytest

from course.sims.registry import SIMS

pytestmark = pytest.mark.browser

MEASURE = r"""
root => {
  const rgba = (s) => {
    const m = s.match(/rgba?\(([^)]+)\)/);
    if (!m) return null;
    const v = m[1].split(/[ ,\/]+/).filter(Boolean).map(Number);
    return [v[0], v[1], v[2], v.length > 3 ? v[3] : 1];
  };
  const over = (top, under) => top.slice(0, 3).map((c, i) => top[3] * c + (1 - top[3]) * under[i]);
  const htmlBackground = (el) => {
    for (let e = el; e; e = e.parentElement) {
      const c = rgba(getComputedStyle(e).backgroundColor);
      if (c && c[3] > 0) return c[3] >= 1 ? c.slice(0, 3)
        : over(c, htmlBackground(e.parentElement) || [255, 255, 255]);
    }
    return [255, 255, 255];
  };
  const SHAPES = new Set(["rect", "circle", "ellipse", "polygon", "path"]);
  const lum = (c) => {
    const l = c.map((v) => {
      v /= 255;
      return v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4;
    });
    return 0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2];
  };
  const out = [];
  for (const t of root.querySelectorAll("svg text")) {
    if (!t.textContent.trim()) continue;
    t.scrollIntoView({ block: "center", inline: "center" });   // elementsFromPoint sees
    const box = t.getBoundingClientRect();                     // only the viewport
    if (box.width === 0 || box.height === 0) continue;
    const st = getComputedStyle(t);
    const fg = rgba(st.fill);
    if (!fg) continue;
    const x = box.left + box.width / 2, y = box.top + box.height / 2;
    const layers = [];
    let base = null;
    for (const e of document.elementsFromPoint(x, y)) {
      if (e === t || t.contains(e)) continue;
      if (e instanceof SVGElement && SHAPES.has(e.tagName)) {
        const s = getComputedStyle(e);
        const f = rgba(s.fill);
        if (!f || f[3] === 0 || s.fill === "none") continue;
        const a = f[3] * Number(s.fillOpacity) * Number(s.opacity);
        if (a <= 0) continue;
        layers.push([f[0], f[1], f[2], a]);
        if (a >= 1) { base = f.slice(0, 3); break; }
      } else if (!(e instanceof SVGElement)) {
        base = htmlBackground(e);
        break;
      }
    }
    let bg = base || htmlBackground(t.closest("svg"));
    for (const l of layers.reverse()) bg = over(l, bg);
    const text = over(fg, bg);
    const [a, b] = [lum(text), lum(bg)].sort((p, q) => q - p);
    const size = parseFloat(st.fontSize), bold = Number(st.fontWeight) >= 700;
    out.push({ text: t.textContent.trim().slice(0, 40), attr: t.getAttribute("fill"),
               fill: st.fill, ratio: (a + 0.05) / (b + 0.05),
               large: size >= 24 || (bold && size >= 18.66), size });
  }
  return out;
}
"""


def _norm(colour: str) -> str:
    """'#b45309' -> 'rgb(180, 83, 9)', as getComputedStyle writes it."""
    c = colour.lstrip("#")
    if len(c) == 3:
        c = "".join(ch * 2 for ch in c)
    return f"rgb({int(c[0:2], 16)}, {int(c[2:4], 16)}, {int(c[4:6], 16)})"


@pytest.mark.parametrize("name", sorted(SIMS))
def test_svg_text_keeps_its_colour_and_reads_at_aa_contrast(sim_page, name):
    _, root = sim_page(name)
    texts = root.evaluate(MEASURE)
    assert texts, f"{name}: no SVG text measured"
    recoloured = [t for t in texts if t["attr"] and t["attr"].startswith("#")
                  and _norm(t["attr"]) != t["fill"]]
    assert not recoloured, f"{name}: text drawn in another colour than its fill: {recoloured}"
    low = [(t["text"], round(t["ratio"], 2), t["fill"]) for t in texts
           if t["ratio"] < (3.0 if t["large"] else 4.5)]
    assert not low, f"{name}: SVG text below WCAG AA contrast: {low}"
