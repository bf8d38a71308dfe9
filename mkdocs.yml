# The chuteflow manual. Build: pip install -e '.[docs]' && mkdocs build --strict  (output in site/)
# Preview while editing: mkdocs serve
site_name: chuteflow
site_description: Discrete-element simulation of granular flow down inclined chutes
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - content.code.copy
    - search.highlight

# what the study folders hold besides their reports: checkpoints, datasets, scripts (not pages of the manual)
exclude_docs: |
  *.h5
  *.nc
  *.sh
  *.py
  *.html
  cases/
  walton1993/deep/N*/
  studies/state/

validation:
  nav:
    omitted_files: info
    not_found: warn
    absolute_links: info
  links:
    not_found: warn
    absolute_links: info
    unrecognized_links: warn
    anchors: warn

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_reference.py
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:        # --8<-- "examples/...": the example files themselves, from the repository root
      base_path: ["."]
      check_paths: true
  - pymdownx.superfences

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

nav:
  - Getting started:
      - index.md
      - Examples: examples.md
  - User guide:
      - Configuration: guide/configuration.md
      - Running and resuming: guide/running.md
      - Outputs and how to open them: guide/outputs.md
      - Beds, walls and materials: guide/beds.md
      - Sweeps, Dask and SLURM: guide/sweeps.md
      - Local rheology: guide/rheology.md
      - The GPU engine: guide/gpu.md
  - Physics:
      - physics/index.md
      - Walton-Braun normal force: physics/walton-braun.md
      - Walton tangential force: physics/walton.md
      - Linear spring-dashpot (gran/hooke/history): physics/linear.md
      - Hertz-Mindlin: physics/hertz-mindlin.md
      - Rolling resistance: physics/rolling.md
      - Time step, integration, energy: physics/integration.md
      - Steady state and intervals: physics/steady-state.md
  - Reproduced studies:
      - studies/index.md
      - Walton 1993: studies/walton1993.md
      - Silbert et al. 2001: studies/silbert2001.md
      - Base roughness: studies/roughness.md
      - Reports:
          - Walton 1993, full study: walton1993/report.md
          - Walton 1993, what the verdicts rest on: walton1993/README.md
          - Walton 1993, deep flows: walton1993/deep-flows.md
          - Walton 1993, deep flows run long: walton1993/deep/README.md
          - Walton 1993, deep flows run long, report: walton1993/deep/report.md
          - Walton 1993, deep flows run long, verdicts: walton1993/deep/verdicts.md
          - Walton 1993, start independence: walton1993/start-independence.md
          - Walton 1993, quick study: walton1993-quick/report.md
          - Silbert 2001, both studies: silbert2001/README.md
          - Silbert 2001, full study: silbert2001/full/report.md
          - Silbert 2001, quick study: silbert2001-quick/report.md
          - Base roughness: roughness/README.md
  - Performance:
      - performance.md
      - Steady verdict error rates: steady_power.md
  - Architecture: architecture.md
  - Reference:
      - Configuration: reference/configuration.md
      - Command line: reference/cli.md
      - Python API: reference/api.md
  - Contributing: contributing.md

hooks:
  - docs/hooks.py
