site_name: SDA — Social Dynamics Adaptation
site_description: Social-navigation research on MuJoCo and TorchRL, reproducing "Following the Human Thread in Social Navigation" (ICLR 2025)
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The task and simulator: task.md
  - Transforms: transforms.md
  - Training: training.md
  - Evaluation and analysis: evaluation.md
  - The paper's tables and sweeps: tables.md
  - Scaling: scaling.md
  - Reliability: reliability.md
  - Benchmarks: benchmarks.md
  - Deviations: deviations.md
  - Results: results.md
  - API: api.md
markdown_extensions:
  - admonition
  - pymdownx.details
  - pymdownx.superfences
  - tables
  - toc:
      permalink: true
  - pymdownx.snippets:
      # result tables are included from the files the scripts write, never retyped
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            docstring_style: sphinx
            members_order: source
