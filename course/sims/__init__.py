"""Simulation models behind the course's interactive benches.

Each model takes plain numbers and returns plain data (floats, lists,
dicts), so the same model drives a chapter's figures, its ensemble claims
and the browser front end.  Inputs are checked with :mod:`course.validate`;
estimation code comes from the labs or :mod:`course.numerics`.
"""
