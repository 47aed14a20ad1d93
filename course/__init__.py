"""Shared plumbing for the course, in folders named for what they hold.

The estimation code a lab asks for lives in the reference lab packages
(``nis_lab``, ``wls_lab``, ``irls_lab``).  Around it:

``course.book``      the book machinery: ledger, mdmath, figures, Sphinx extension, build
``course.figs``      figure builders, one module per chapter (registered, seeded)
``course.plots``     the house plotting style and small drawing helpers
``course.sims``      the simulation models behind the six interactive benches
``course.numerics``  chapter-only numerics (no lab asks for them)
``course.labs``      lab tooling: the lab registry and the stub generator
``course.timing``    the one timing helper (fastest of several runs)
``course.validate``  one input check per idea (counts, positive reals, ranges, symmetry)
``course.paths``     where things are
"""
