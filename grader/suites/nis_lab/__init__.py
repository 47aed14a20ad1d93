"""Hidden suite of nis_lab: grading settings (the tests are the test_*.py files)."""

NO_INV_PENALTY = 10.0          # points taken off when an explicit inverse is found
PUBLIC_POINTS = 1.0            # each public check in labs/nis_lab/tests
HIDDEN_VISIBILITY = "after_due_date"
# Imported in the worker before the student's package (trusted code, in the
# sandbox): most submissions need these, and importing them while this side
# loads pytest overlaps the two start-ups instead of running them in turn.
WORKER_PREIMPORT = ("scipy.special",)
