"""Shared, non-estimation plumbing for the course.

The estimation code itself lives in the reference lab packages (``nis_lab``,
``wls_lab``, ``irls_lab``).  This package holds what the chapters need around
it, in one place:

``course.ledger``     the worked-number ledger: every number in the prose is
                      computed, glued, and compared with what the lesson printed
``course.figures``    deterministic matplotlib figures, one registry, one command
``course.plots``      the house plotting style and small drawing helpers
``course.sims``       the simulation models behind the six interactive benches
``course.mdmath``     formatting computed values into Markdown/LaTeX derivations
``course.build``      ``make book``: cache invalidation and the Jupyter Book build
``course.sphinxext``  Sphinx glue: local MathJax, ledger/errata pages, notebook downloads
"""
