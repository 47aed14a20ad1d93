"""The course's sandboxed autograder: ``python -m grader grade|batch|selftest``.

Student code never runs in the process that decides a score: hidden tests run
here and call the submission through a bubblewrap-sandboxed worker over a
data-only channel (see ``grader.sandbox``, ``grader.channel``).
"""
