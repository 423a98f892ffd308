site_name: gwac
site_description: >-
  Mobile-robot path planning among static and moving polygon obstacles: the GWAC planner
  (GA + Dijkstra off-line, wait/accelerate/maneuver on-line).
docs_dir: docs
site_dir: site
exclude_docs: |
  _ext/
copyright: MIT licence

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

nav:
  - Overview: index.md
  - Getting started: getting-started.md
  - Command line: cli.md
  - File formats: format.md
  - Grid maps: maps.md
  - Crowds: crowds.md
  - How it works:
      - The static phase: static-phase.md
      - The genetic planner: ga.md
      - The on-line phase: online.md
  - Figures and the demo: figures.md
  - Benchmarks: benchmarks.md
  - Crowds benchmark: crowds-benchmark.md
  - Benchmark experiments: bench.md
  - Architecture: architecture.md
  - API reference:
      - Contents: api/index.md
      - gwac (public API): api/gwac.md
      - gwac.errors: api/errors.md
      - gwac.geometry: api/geometry.md
      - gwac.scenario: api/scenario.md
      - gwac.evaluation: api/evaluation.md
      - gwac.planning: api/planning.md
      - gwac.online: api/online.md
      - gwac.maps: api/maps.md
      - gwac.bench: api/bench.md
      - gwac.plotting: api/plotting.md
      - gwac.cli: api/cli.md
  - Changelog: changelog.md

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/_ext/griffe_sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: [__all__, source]
            filters: ["!^_"]
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: [!relative $config_dir]
      check_paths: true
  - tables
  - toc:
      permalink: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
