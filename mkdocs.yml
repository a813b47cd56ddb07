# make docs: mkdocs build --strict (warnings are errors), site in runs/site
site_name: granular_clock
site_description: Event-driven simulation, analysis and model of the granular clock
docs_dir: docs
strict: true
theme:
  name: mkdocs
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Guides:
      - Run files, exports, conventions: files.md
      - Input limits: input.md
      - Geometry of the box: geometry.md
      - The empirical model: model.md
      - Signal analysis: analysis.md
      - Escape rates and the fitted model: rates.md
      - The clock at size ratios 4 and 6: ratio.md
      - Sweeps: sweeps.md
      - Studies: studies.md
      - "Figure: the ratio search": figures/ratio_search.md
      - "Table: the test of a model": figures/model_test.md
      - Figures: figures.md
      - Installing and versions: install.md
      - Testing: testing.md
  - Reference:
      - granular_clock: reference/package.md
      - Configuration: reference/config.md
      - Simulation (md): reference/md.md
      - Files (io): reference/io.md
      - Analysis: reference/analysis.md
      - Model: reference/model.md
      - Figures (plots): reference/plots.md
      - Units and notebooks: reference/extras.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            merge_init_into_class: true
# every link and every anchor must resolve and every page be in the navigation:
# with strict, make docs (and so make test) fails otherwise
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
