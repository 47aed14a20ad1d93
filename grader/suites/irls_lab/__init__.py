"""Hidden suite of irls_lab: grading settings (the tests are the test_*.py files)."""

NO_INV_PENALTY = 10.0          # points taken off when an explicit inverse is found
PUBLIC_POINTS = 1.0            # each public check in labs/irls_lab/tests
HIDDEN_VISIBILITY = "after_due_date"
