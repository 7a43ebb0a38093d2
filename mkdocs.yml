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
exclude_docs: |
  conftest.py
nav:
  - Home: index.md
  - Environments:
      - The environments: environment.md
      - "ActuatorNet-v0 (reach)": envs/reach.md
      - "ActuatorNetHold-v0 (hold)": envs/hold.md
      - "ActuatorNetGoal-v0 (goal)": envs/goal.md
  - Baselines:
      - Push-Cage-Squeeze: pcs.md
      - The unmonitored element: roadmap.md
      - "The model-predictive planner": mpc.md
  - Training how-to: training.md
  - Evaluate your agent: evaluate.md
  - Results:
      - The comparison: comparison.md
      - "Leaderboard (1.0.0)": leaderboard.md
      - "Full report (1.0.0)": results/report.md
  - API:
      - actuator_env: api/actuator_env.md
      - baselines: api/baselines.md
      - training: api/training.md
  - Development:
      - Development: development.md
      - Architecture: architecture.md
      - Design notes: design.md
      - Reliability: reliability.md
      - Speed: speed.md
      - Changelog: changelog.md
  - Lab notes:
      - lab/index.md
      - "2026-12-14 Speed: the redesign and 0.3.0": lab/2026-12-14-speed.md
      - "2026-12-14 The DAgger agents": lab/2026-12-14-dagger-agents.md
      - "2026-12-15 PPO and SAC from scratch": lab/2026-12-15-set-from-scratch.md
      - "2026-12-15 Threads with a busy core": lab/2026-12-15-threads.md
      - "2026-12-17 RL from an imitation start": lab/2026-12-17-rl-from-imitation.md
      - "2026-12-17 Exploration in log amplitude": lab/2026-12-17-log-amplitude.md
      - "2026-12-17 Speed: 0.6.0, the reset key": lab/2026-12-17-speed.md
      - "2026-12-17 to 12-20 Holding at noise 2": lab/2026-12-17-holding-at-noise-2.md
      - "2026-12-18 Speed: cached observation sizes": lab/2026-12-18-speed.md
      - "2026-12-20 Speed: look-ahead, resets, BLAS": lab/2026-12-20-speed.md
      - "2026-12-20 Residual RL on PCS": lab/2026-12-20-residual-pcs.md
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
