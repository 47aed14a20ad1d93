# Table of contents (Jupyter Book 1, jb-book format).
format: jb-book
root: book/intro
parts:
  - caption: Front matter
    chapters:
      - file: book/notation
  - caption: Chapters
    numbered: true
    chapters:
      - file: book/ch0_lying_filter
  - caption: Back matter
    chapters:
      - file: book/errata
      - file: book/ledger
  - caption: Labs
    chapters:
      - file: book/labs/nis_lab
      - file: book/labs/wls_lab
      - file: book/labs/irls_lab
