site_name: pudrive
site_description: Does an RL agent drive better when it knows its perception is uncertain? A SUMO reproduction.
docs_dir: docs
# Where the site and the repository are published: set by whoever publishes them (the
# clone does not know); unset, the site builds without them.
site_url: !ENV [PUDRIVE_SITE_URL, null]
repo_url: !ENV [PUDRIVE_REPO_URL, null]
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Getting started: index.md
  - A tour: guide.md
  - The environment: environment.md
  - The study's specification: specification.md
  - Command line: cli.md
  - Configuration reference: configuration.md
  - Writing your own traffic: traffic.md
  - Adding a perturbation case: perturbations.md
  - Reading a run folder: run-folder.md
  - Watching episodes: watching.md
  - Sweeps and Ray: sweeps.md
  - Docker: docker.md
  - The study's findings: findings.md
  - The calibration: calibration.md
  - Performance and runtimes: performance.md
  - Decisions the paper leaves open: decisions.md
  - API: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: sphinx
            show_source: false
            members_order: source
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
hooks:
  - docs/hooks.py
exclude_docs: |
  make_mask_figure.py
  hooks.py
