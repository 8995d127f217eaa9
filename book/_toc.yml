format: jb-book
root: generated/intro
parts:
  - caption: The reproduction
    chapters:
      - file: generated/reproduced
      - file: generated/robots
      - file: generated/world
      - file: generated/data
      - file: generated/methods
      - file: generated/results
      - file: generated/error_analysis
      - file: generated/comparison
      - file: generated/beyond
      - file: bibliography
  - caption: The manual
    chapters:
      - file: generated/own_data
      - file: cli
      - file: generated/variants
      - file: generated/reproducibility
      - file: generated/provenance
  - caption: The pipeline's notebooks, as executed
    chapters:
      - file: generated/notebooks/index
        sections:  # in stage order, figures by number (a glob sorts fig10 before fig1_)
          - glob: generated/notebooks/0[1-8]_*
          - glob: generated/notebooks/09_figure_fig?_*
          - glob: generated/notebooks/09_figure_fig??_*
          - glob: generated/notebooks/[1-9][0-9]_*
