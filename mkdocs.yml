# The documentation site: `make docs` builds it into site/ (strict: any warning fails), and
# `make test` builds it too. README.md stays the front door; docs/index.md points to it.
# A nav entry of a missing file fails the strict build: add pages here when they land.
site_name: landmark-rl
site_description: Sarsa(λ), SarsaLandmark and automatic landmark discovery (MDD, DDCF) on POMDPs
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
exclude_docs: |
  incoming/
validation:
  omitted_files: info
  absolute_links: info
  unrecognized_links: warn
  anchors: info
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Architecture: architecture.md
  - Map format: map-format.md
  - Continuous spaces: continuous.md
  - Experiments: experiments.md
  - Your experiments:
      - Overview: tools.md
      - Many seeds: seeds.md
      - Comparing runs: compare.md
      - Saving and evaluating: evaluate.md
      - Per-run logs: logs.md
  - Results schema: results-schema.md
  - Semantics: semantics.md
  - Paper map: paper-map.md
  - Decisions: decisions.md
  - Reports:
      - Full reproduction report: results/report.md
      - MiniGrid report: results/minigrid/report.md
      - Generated maps, beyond trace cutting: results/beyond_generated/report.md
      - Continuous spaces report: results/continuous/report.md
  - API reference:
      - Overview: api/index.md
      - Learning (agents): api/agents.md
      - Models (model): api/model.md
      - Domains: api/domains.md
      - Gymnasium (env): api/env.md
      - Discovery: api/discovery.md
      - Continuous spaces: api/continuous.md
      - .POMDP files (io): api/io.md
      - Experiments: api/experiments.md
      - Report: api/report.md
      - Figures: api/figures.md
      - Errors: api/errors.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            # Sphinx roles (:class:`…`) of the docstrings as links (docs/decisions.md#docs-cross-references).
            extensions:
              - tools/griffe_sphinx_roles.py:SphinxRoles
            # Docstrings document "a, b: ..." pairs and untyped returns; not errors of the code.
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: false
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
