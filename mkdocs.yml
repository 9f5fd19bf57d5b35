site_name: flapcli
site_description: Design studies of flapping-wing micro air vehicles controlled by biased split-cycle wingbeats
copyright: Copyright &copy; 2026 flapcli developers (MIT licence)
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/api_reference.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - Guides:
      - Getting started: guides/getting-started.md
      - Vehicles and missions: guides/vehicles-and-missions.md
      - The controller: guides/controller.md
      - Designing on the simplified model: guides/controller-design-models.md
      - Design studies: guides/design-studies.md
      - Robustness: guides/robustness.md
      - Figures: guides/figures.md
      - Attitude: guides/attitude.md
  - Reference:
      - Configuration files: reference/configuration.md
      - Output files: reference/outputs.md
      - Python API: reference/api.md
  - Theory:
      - The model: theory/model.md

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
