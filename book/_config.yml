# Jupyter Book v1 (Sphinx): builds offline. Notebooks are shown as executed by the pipeline.
title: "forceest — force estimation on the dVRK Classic and Si, reproduced"
author: the forceest contributors
copyright: "2026"
only_build_toc_files: true
execute:
  execute_notebooks: "off"
parse:
  myst_enable_extensions:
    - dollarmath
    - amsmath
    - colon_fence
    - deflist
bibtex_bibfiles:
  - references.bib
sphinx:
  extra_extensions:
    - sphinx-mathjax-offline
    - forceest.book.sphinx_ext  # no Thebe scripts on any page (the book runs no code in the browser)
  config:
    numfig: false  # the captions carry the paper's numbers (book/boxes.fig_number): no count of Sphinx's own
    html_static_path: ["_static"]
    html_css_files: ["forceest.css"]
    bibtex_reference_style: author_year
    html_show_copyright: false
    smartquotes: false  # "--in" stays two hyphens (the command line page), quotes stay as typed
    html_use_index: false  # no general index page: nothing in the book is indexed, so it would be empty
    html_last_updated_fmt: null  # no "Last updated on" footer: only the provenance page differs between builds
    nb_render_markdown_format: myst
    suppress_warnings: ["mystnb.unknown_mime_type"]
    html_theme_options:
      secondary_sidebar_items: []
      use_download_button: false
      use_fullscreen_button: false
      use_repository_button: false
      use_issues_button: false
      use_edit_page_button: false
      launch_buttons: {}
html:
  use_issues_button: false
  use_repository_button: false
  use_edit_page_button: false
  use_multitoc_numbering: false
launch_buttons:
  notebook_interface: ""
  binderhub_url: ""
  colab_url: ""
  thebe: false
latex:
  latex_documents:
    targetname: book.tex
