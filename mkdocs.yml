site_name: ActuatorNet
site_description: >-
  Gymnasium environments, the Push-Cage-Squeeze planner and Stable-Baselines3 agents for actuator
  networks that guide a moving element with inverse-square potential fields.
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - The environments: environment.md
  - Push-Cage-Squeeze: pcs.md
  - The unmonitored element: roadmap.md
  - The model-predictive planner: mpc.md
  - The comparison: comparison.md
  - "Leaderboard (1.0.0)": leaderboard.md
  - "The comparison: full report (1.0.0)": results/report.md
  - Training: training.md
  - Speed: speed.md
  - Reliability: reliability.md
  - Development: development.md
  - Design notes: design.md
  - Architecture: architecture.md
  - API reference:
      - actuator_env: api/actuator_env.md
      - baselines: api/baselines.md
      - training: api/training.md
  - Changelog: changelog.md
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: info
    unrecognized_links: warn
