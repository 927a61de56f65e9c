site_name: irlbench
site_description: A unified benchmark suite for inverse reinforcement learning and imitation learning
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - admonition
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Methods: methods.md
  - Tasks and experts: tasks.md
  - Running a suite: running.md
  - Results and the report: results.md
  - Adding a method: adding-a-method.md
  - Reproducibility: reproducibility.md
  - Performance: performance.md
  - Measured results: measured.md
  - Code layout: architecture.md
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
