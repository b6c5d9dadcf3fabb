site_name: cvtlab
site_description: Model, simulate and tune rubber V-belt CVTs (flyweight primary, helix secondary)
copyright: Copyright &copy; 2026 the cvtlab developers (MIT licence)
docs_dir: docs
exclude_docs: |
  hooks/
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Light mode

hooks:
  - docs/hooks/cvtlab_docs.py

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: false
            separate_signature: true
            filters: ["!^_"]
            heading_level: 2
            extensions:
              - docs/hooks/griffe_roles.py:SphinxRoles

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Install: install.md
  - Guides:
      - Command line: cli.md
      - Python: python.md
      - Tuning: tuning.md
      - The ten-step procedure: procedure.md
      - Calibrate to your vehicle: calibration.md
      - The tuner's logbook: logbook.md
      - The web app: app.md
      - The tune sheet: report.md
      - Parts and mass properties: parts.md
      - Altitude and air temperature: altitude.md
  - The model:
      - Physics: physics.md
      - The tyre at the launch: tyre.md
      - The thesis in cvtlab: thesis.md
      - Validation: validation.md
      - Architecture: architecture.md
  - Reference:
      - Setup files: setup-file.md
      - API:
          - The facade (cvtlab.api): api/facade.md
          - Experiments: api/experiments.md
          - Model and options: api/model.md
          - Results: api/results.md
          - Metrics: api/metrics.md
  - Project:
      - Benchmarks: benchmarks.md
      - Development: development.md
