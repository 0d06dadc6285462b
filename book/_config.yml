title: "Smoothed gear backlash in a driveline: a reproducible companion"
author: The driveline companion team
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [_build, "**.ipynb_checkpoints"]

execute:
  execute_notebooks: force      # every build runs every notebook
  timeout: -1                   # no limit per cell: a cell that waits for its study waits as long as it takes
                                # (a busy machine is slow, not wrong); a study that fails says so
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
  # the book's own extension (book/_ext/driveline_book.py): each chapter's results files served and
  # linked, the API reference's driveline-module directive
  local_extensions:
    driveline_book: _ext
  extra_extensions: [sphinx-mathjax-offline, sphinx.ext.autodoc, numpydoc]
  config:
    # the API reference: autodoc reads the docstrings (numpydoc style) of the package as it is imported
    autodoc_member_order: bysource
    autodoc_typehints: signature
    numpydoc_show_class_members: false
    numpydoc_class_members_toctree: false
    numpydoc_xref_param_type: false
    # the offline build has no inventories of other projects (no intersphinx: no network), so the
    # types of numpy, pandas, matplotlib and the standard library in signatures cannot be linked
    nitpick_ignore_regex:
      - [py:class, "(numpy|pandas|matplotlib|scipy|pathlib|concurrent|collections|numbers|enum|typing|subprocess)(\\..*)?"]
      - [py:class, "(np|pd|npt)\\..*"]
      # private helpers named in signatures: an HTML fragment, the exact solver's internal state
      - [py:class, "driveline\\.report\\._HTML"]
      - [py:class, "driveline\\.exact\\._Exact"]
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    nb_merge_streams: true
    html_show_sourcelink: false
    numfig: false
