# Table of contents (Jupyter Book 1, jb-book format).
format: jb-book
root: book/intro
parts:
  - caption: Front matter
    chapters:
      - file: book/notation
  - caption: Chapters
    chapters:
      - file: book/ch0_lying_filter
      - file: book/ch1_covariance
      - file: book/ch2_least_squares
      - file: book/ch3_robust_costs
      - file: book/ch4_fitting_bench
  - caption: Labs
    chapters:
      - file: book/labs/nis_lab
      - file: book/labs/wls_lab
      - file: book/labs/irls_lab
  - caption: Practice
    chapters:
      - file: book/drills
  - caption: Back matter
    chapters:
      - file: book/errata
      - file: book/ledger
      - file: book/bibliography
      - file: book/instructor_guide
