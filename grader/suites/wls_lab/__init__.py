"""The hidden suite of wls_lab: its tests are the test_*.py files; its settings are in
course.labs."""
