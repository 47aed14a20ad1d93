"""Chapter modules: the computations behind each chapter's numbers, importable and tested.

A chapter page (``book/chN_*.md``) is lesson text with short teaching cells.
What used to be a second, hidden program in its ``remove-cell`` cells lives
here instead, one module per chapter (``course.chapters.ch1`` for Chapter 1):

* **compute** functions, one per section or experiment, each returning a
  frozen, named result record (a ``dataclass(frozen=True)``) -- no ledger, no
  glue, so ``tests/chapters/`` can call them without building the book;
* **record** functions, one per section, which take a
  :class:`course.book.lesson.LessonLedger` and a result, and record every
  number against the lesson data in ``book/lesson/chN.toml`` (and glue the
  section's derivations and figures).

A chapter's hidden cell for a section is then one call of each.
"""
