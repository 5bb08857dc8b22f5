# The documentation site: `pip install -e ".[docs]"`, then `mkdocs serve` (live) or
# `mkdocs build --strict` (into build/site/, which git ignores). The reference pages are
# generated from the code at build time by docs/hooks/, which also runs the tutorial to
# show its outputs and figures (about 15 s once the kernels are compiled;
# ANTAGONIST_DOCS_EXECUTE=0 skips it).
site_name: antagonist
site_description: >-
  Simulation, analysis and bio-inspired control of joints driven by antagonistic Hill-type muscles
copyright: Copyright &copy; 2026 antagonist developers, MIT License

docs_dir: docs
site_dir: build/site
exclude_docs: |
  hooks/

theme:
  name: material
  font: false          # no web fonts fetched by the reader's browser
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - toc.follow
    - search.highlight
    - content.code.copy
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle:
        icon: material/weather-night
        name: Dark mode
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle:
        icon: material/weather-sunny
        name: Light mode

hooks:
  - docs/hooks/docs_site.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            # param(...) fields: their real defaults and a docstring from their metadata.
            extensions:
              - docs/hooks/griffe_params.py:ParamFields
            docstring_style: numpy
            # A class docstring's closing sentence after its Parameters section
            # (ActivationSchedule's "Use constant() ...") reads as a parameter to griffe.
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: false
            filters: ["!^_"]
            heading_level: 2
            summary: true

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial: tutorial.md
  - Guide:
      - The model: model.md
      - The controller: controller.md
      - Scenario files: scenarios.md
      - Sweeps: sweeps.md
      - Extending: extending.md
  - Reference:
      - Scenario file: reference/scenario-file.md
      - Sweep file: reference/sweep-file.md
      - Command line: reference/cli.md
      - Python API:
          - antagonist: reference/api/index.md
          - Scenarios: reference/api/scenario.md
          - Controller: reference/api/control.md
          - Drives: reference/api/drives.md
          - Sweeps: reference/api/sweep.md
          - Analysis and plotting: reference/api/analysis.md
  - Changelog: changelog.md
  - Citing: citing.md
