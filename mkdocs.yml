# The docs site: `make docs` builds it into build/site with --strict (a broken link or anchor fails),
# and `make test` runs the same build. The API reference is read from the docstrings by mkdocstrings.
site_name: rz — wheel normal reaction on soft soil
site_description: Real-time wheel normal reaction and its soil, traction and steering limits on ROS 2 Jazzy
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  features: [navigation.sections, navigation.top, content.code.copy, search.highlight]
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [ros_pkgs/rz_model]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: true
            heading_level: 2
nav:
  - Home: index.md
  - The model and the observer: model.md
  - Commands: commands.md
  - Parameters: parameters.md
  - On your vehicle: vehicle.md
  - Interfaces:
      - Topics and messages: topics.md
      - /diagnostics and the alarms: diagnostics.md
      - Nodes, lifecycle and parameters: nodes.md
  - Offline analysis: analysis.md
  - Reliability: reliability.md
  - Performance: performance.md
  - API reference: api.md
