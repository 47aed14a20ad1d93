"""The front matter that makes a Markdown file a MyST notebook page (for tests that build one)."""

HEADER = """---
jupytext:
  text_representation:
    extension: .md
    format_name: myst
kernelspec:
  display_name: Python 3
  language: python
  name: python3
---

"""
