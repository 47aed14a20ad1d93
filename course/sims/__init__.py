"""Simulation models behind the course's interactive benches.

Each model takes plain numbers and returns plain data (floats, lists,
dicts), so the same model drives a chapter's figures, its ensemble claims
and, later, a browser front end.
"""
