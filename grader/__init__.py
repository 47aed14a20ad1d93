"""The course's sandboxed autograder: ``python -m grader grade|batch|selftest``.

Student code never runs in the process that decides a score: hidden tests
run here and call the submission through a bubblewrap-sandboxed worker over
a data-only channel.  The files, by role:

Inside the sandbox (``grader/sandbox/``; standard library and NumPy only)
    ``channel`` (wire format), ``protocol`` (typed messages), ``worker``,
    ``zygote``, ``spy`` (inverse spy), ``confine`` (limits, privileges).

Making the sandbox (trusted)
    ``launch`` (what the sandbox sees, the bubblewrap command),
    ``workers`` (handles on worker and zygote processes), ``limits``.

Deciding a score (trusted)
    ``pipeline`` (``grade()``: intake -> worker -> checks -> suites -> score ->
    reports), ``intake`` (the clean copy of a submission), ``noinv`` (the
    static no-inverse checker), ``session`` (one submission's worker, budget
    and callbacks), ``student`` (``student.f(...)`` for hidden tests),
    ``labproxy`` (the ``<lab>`` module public checks import), ``failures``
    (what a student's call can do instead of answering), ``plugin`` (the
    pytest plugin: markers, fixtures, outcomes), ``harness`` (what hidden
    tests are written with), ``report`` (results.json, feedback.md,
    grader.log), ``suites/`` (the hidden tests).

Around it (trusted)
    ``batch`` (many submissions, parallel jobs), ``gradebook`` (nbgrader),
    ``selftest``, ``__main__`` (the command line).

The labs and their grading settings come from one registry, :mod:`course.labs`.
"""
