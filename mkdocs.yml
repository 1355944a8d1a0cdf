# The documentation site: `pip install -e ".[docs]" && mkdocs serve` (tests/test_docs.py builds it
# with --strict: a broken link, a missing page or an unresolved API reference fails the suite).
site_name: Talon robustness testbed
site_description: Contact and grasp robustness (CR, PCR, PGR) on a MuJoCo Instrumented Talon
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - toc.follow
    - content.code.copy

# Generated at build time (docs/hooks.py): the CLI reference from talon.cli.build_parser(), the
# study's tables from docs/validate/*/summary.json, the benchmark's from docs/data/bench.json.
hooks:
  - docs/hooks.py

exclude_docs: |
  hooks.py

validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - admonition
  - attr_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            heading_level: 2

nav:
  - Home: index.md
  - Getting started:
      - Start-up and the first compile: start-up.md
      - Examples: examples.md
      - What the viewer shows: viewer.md
  - Using the testbed:
      - Running scenarios: running.md
      - The simulated talon and snapshots: simulated-talon.md
      - Contact models: contact-models.md
      - Bring your own hand: hands.md
      - The shipped hands: hands-shipped.md
      - Objects: objects.md
      - The grip controller: grip.md
      - The grasp snapshot file: grasp-file.md
      - Input limits: input-limits.md
      - Command-line reference: cli.md
  - The measures:
      - What CR, PCR and PGR are: measures.md
      - How the engine computes them: engine.md
  - Results:
      - The validation study: validation.md
      - The study's statistics: statistics.md
      - The paper's experiment, its own way: paper-sensing.md
      - Performance: performance.md
  - For developers:
      - Architecture and contributing: architecture.md
      - Dependencies: dependencies.md
  - API reference:
      - robustness: api/robustness.md
      - talon (run loop, runner, simulator): api/talon.md
      - scenarios: api/scenarios.md
