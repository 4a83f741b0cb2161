site_name: selfright
site_description: >-
  Mechanics of ground self-righting with wings: planar statics, falling model, energy
  landscapes, MuJoCo experiments and trial analysis.
repo_name: selfright
docs_dir: docs
site_dir: site
exclude_docs: |
  hooks/
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    # "/page.md" is a page of docs/: docstrings link to pages this way, wherever they are shown
    absolute_links: relative_to_docs
    unrecognized_links: warn

theme:
  name: material
  font: false  # system fonts: the site reads offline, nothing is fetched to view it
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - content.code.copy
    - search.highlight
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - A robot designer's study: tutorials/designer.md
      - A tracked trial: tutorials/biomechanist.md
      - A sweep on a Dask cluster: tutorials/dask.md
      - From CAD to a P_right map: tutorials/cad-robot.md
  - Reference:
      - Conventions: conventions.md
      - Morphology: morphology.md
      - Presets: presets.md
      - Inputs, units and ranges: inputs.md
      - Command line: cli.md
  - Models:
      - Planar quasi-static analysis: planar.md
      - Falling model: falling.md
      - Heading model: heading.md
      - Energy landscapes: landscape.md
      - Robots from CAD: assembly.md
      - Wing joint and roll: roll.md
      - Simulation: simulation.md
      - Terrain: terrain.md
      - Your robot in the simulator: robots.md
      - Motion schedules: schedules.md
      - Attempts until righted: attempts.md
      - The leg-assisted robot: leg-robot.md
      - Trial analysis: trials.md
      - Tracking, cameras and IMUs: tracking.md
      - Protocols and P_right: protocols.md
      - Experiments: experiments.md
      - Design maps: design.md
      - Calibration: calibration.md
  - Reproducing the study: reproducing.md
  - API:
      - Package and infrastructure: api/core.md
      - geometry: api/geometry.md
      - models: api/models.md
      - trials: api/trials.md
      - presets: api/presets.md
      - sim: api/sim.md
      - experiments: api/experiments.md
      - calibration: api/calibration.md
      - report: api/report.md
      - cli: api/cli.md
  - Contributing:
      - Architecture: architecture.md
      - Changelog: changelog.md

markdown_extensions:
  - abbr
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
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      check_paths: true
  - pymdownx.superfences

hooks:
  - docs/hooks/generated.py
  # The math as MathML, written when the site is built: no page loads anything to show it.
  - docs/hooks/mathml.py

plugins:
  - search
  # An object shown on a theory page and in the API reference: links go to the closer one.
  - autorefs:
      resolve_closest: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_section_style: table
            extensions:
              - docs/hooks/griffe_rest.py
            filters: ["!^_"]
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            show_source: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            signature_crossrefs: true
            summary: true
