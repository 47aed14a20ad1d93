"""The hidden suite of nis_lab: its tests are the test_*.py files; its settings are in
course.labs."""
