# `make test` runs these (pre-commit run --all-files); `pre-commit install` runs them on commit.
# Local hooks use the project's own ruff and mypy (the `dev` extra), so no hook is downloaded and
# the versions are those of the environment the tests run in.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
        files: ^(src|tests|benchmarks|tools)/
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
        files: ^(src|tests|benchmarks|tools)/
      - id: mypy
        name: mypy (configuration in pyproject.toml)
        entry: mypy
        language: system
        pass_filenames: false
        files: ^(src/|pyproject\.toml$)
