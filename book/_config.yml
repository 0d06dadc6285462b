title: "Smoothed gear backlash in a driveline: a reproducible companion"
author: The driveline companion team
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [_build, "**.ipynb_checkpoints"]

execute:
  execute_notebooks: force      # every build runs every notebook
  timeout: 600                  # seconds per cell
  allow_errors: false           # a failing cell fails the build
  stderr_output: show

parse:
  myst_enable_extensions: [dollarmath, amsmath, colon_fence, deflist]

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  home_page_in_navbar: true

launch_buttons:
  notebook_interface: ""
  binderhub_url: ""
  thebe: false

sphinx:
  # MathJax served by the site itself (a pinned package bundling MathJax 3.2.2), so formulas
  # render without a network
  extra_extensions: [sphinx-mathjax-offline]
  config:
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    nb_merge_streams: true
    html_show_sourcelink: false
    numfig: false
