# The documentation site: ./run docs builds it into site/ (mkdocs build --strict).
site_name: multilift
site_description: Gymnasium and PettingZoo environments for teams of quadrotors carrying one load.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  scripts/
  results/data/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - search.highlight
    - content.code.copy
extra_css:
  - assets/extra.css
plugins:
  - search
  - gen-files:
      scripts:
        - docs/scripts/gen_pages.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: google
            show_submodules: true
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            extensions:
              - docs/scripts/griffe_roles.py:SphinxRoles
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
