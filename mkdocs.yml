site_name: dockctl
site_description: Batch scenario runner for the two-step planar docking of the HOME-I AUV
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  *.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  links:
    not_found: warn
    anchors: warn
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_reference.py
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guide:
      - Scenarios and campaigns: guide/campaigns.md
      - Outputs: guide/outputs.md
      - Reports: guide/reports.md
      - The Python API: guide/python.md
      - Docking at sea: guide/at-sea.md
      - Case by case: guide/compare.md
      - Rare failures: guide/rare-failures.md
      - Your own controller: guide/own-controller.md
      - A sea that moves: guide/sea-state.md
      - Waves and a docking window: guide/waves.md
      - A camera that sees pixels: guide/camera.md
      - Other vehicles: guide/vehicles.md
      - Logs in Foxglove: guide/foxglove.md
      - Running on a cluster: guide/cluster.md
      - Interruptions and failures: guide/failures.md
  - Reference:
      - Scenario fields: reference/scenario.md
      - Commands: reference/commands.md
      - Python API: reference/api.md
      - The model: model.md
      - The robust variant: robust.md
      - The controller interface: controllers.md
  - Results: tables.md
  - Architecture: architecture.md
