"""The book machinery: what turns a chapter's cells into a checked, rendered page.

``ledger``     every number the prose shows, computed, glued and compared with
               what the lesson printed
``mdmath``     computed values formatted into Markdown/LaTeX derivations
``figures``    deterministic matplotlib figures: one registry, one command
``sphinxext``  Sphinx glue: local MathJax, ledger/errata pages, notebook downloads
``build``      ``make book``: cache invalidation and the Jupyter Book build
"""

import sys

# myst-nb's glue imports nbformat, which imports jsonschema, whose format checkers
# import rfc3987_syntax when it is installed (jupyter-events asks for it): that
# compiles 38 lark grammars at import, about 1.8 s of CPU in every chapter kernel
# (measured: `import myst_nb.ext.glue` 2.0 s user with it, 0.26 s without).  Nothing
# a chapter runs validates an IRI format, and jsonschema treats the module as
# optional (an ImportError is suppressed), so the chapters' kernels go without it.
sys.modules.setdefault("rfc3987_syntax", None)
