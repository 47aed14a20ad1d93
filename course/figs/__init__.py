"""Figure builders, one module per chapter; see course.figures."""
