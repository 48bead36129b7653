# The API reference, built from the package's numpydoc docstrings.
#   make docs            -> build/docs/index.html (strict: a warning fails the build)
# tests/test_package.py builds it in every test run so it cannot rot.
site_name: tabby_widget
site_description: Design 3D-printable surface textures by demonstration, in Jupyter.
docs_dir: docs
site_dir: build/docs
strict: true
# pages link to each other relatively; no site URL is needed to open the build from disk
use_directory_urls: false

theme:
  name: readthedocs
  navigation_depth: 3

nav:
  - Overview: index.md
  - API reference: api.md
  - Command line: cli.md

hooks:
  - scripts/docs_hooks.py

markdown_extensions:
  - admonition
  - toc:
      permalink: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - scripts/griffe_sphinx_roles.py
            docstring_style: numpy
            docstring_section_style: table
            members_order: source
            filters: ["!^_"]
            inherited_members: false
            show_root_heading: true
            show_root_full_path: false
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            show_if_no_docstring: false
            heading_level: 3
