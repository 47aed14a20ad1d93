"""Sphinx extension: serve the simulations' front ends and load them on the pages that mount one.

At ``builder-inited`` the files of :func:`course.sims.web.site_files` (the
loader, one classic script and one ES module per simulation) are written to
``_build/.static-sims/sims`` and added to the static path, so the site serves
them as ``_static/sims/...``: built locally from ``course/sims/js``, nothing
fetched.  A page whose body holds a ``data-sim`` element gets the loader
(a classic, deferred script); other pages load nothing.
"""

from __future__ import annotations

import shutil
from pathlib import Path

LOADER = "sims/loader.js"


def _stage(app) -> None:
    from course.sims.web import site_files

    stage = Path(app.outdir).parent / ".static-sims"
    target = stage / "sims"
    shutil.rmtree(target, ignore_errors=True)
    for rel, text in site_files().items():
        path = target / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf8")
    app.config.html_static_path = list(app.config.html_static_path) + [str(stage)]
    # Sphinx copies the static path only when some page is written: after an edit to a
    # front end alone (course/sims/js, which no page's source or cache key holds) it
    # reports "no targets are out of date" and returns before copying, and the site kept
    # serving the old script.  So a built site's copy is refreshed here, every build.
    served = Path(app.outdir) / "_static" / "sims"
    if served.is_dir():
        shutil.rmtree(served)
        shutil.copytree(target, served)


def _load_on_pages_with_a_sim(app, pagename, templatename, context, doctree):
    if 'data-sim="' in context.get("body", ""):
        app.add_js_file(LOADER, defer="defer")


def setup(app):
    app.connect("builder-inited", _stage)
    app.connect("html-page-context", _load_on_pages_with_a_sim)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
