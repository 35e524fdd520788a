# The documentation site: `pip install -e ".[docs]"`, then `mkdocs serve` (or `mkdocs build --strict`).
site_name: spinax
site_description: Batched, accurate, differentiable rigid-body rotation in JAX.
docs_dir: docs
strict: true
exclude_docs: |
  /api_pages.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      toggle: {icon: material/brightness-7, name: Dark mode}
    - scheme: slate
      toggle: {icon: material/brightness-4, name: Light mode}

markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.highlight
  - pymdownx.superfences

hooks:
  - docs/api_pages.py  # writes the API pages named in the nav below

plugins:
  - search
  - mkdocs-jupyter:
      execute: false  # the notebooks are stored executed; the test suite re-runs them
      include: ["notebooks/*.ipynb"]
      include_source: true
  - mkdocstrings:
      handlers:
        python:
          paths: [src]  # griffe reads the source statically; nothing is imported
          options:
            docstring_style: google
            docstring_options:
              # Docstrings document several parameters on one line ("t0, t1: ...") and keep
              # the types in the signature (jaxtyping), which griffe would warn about.
              warn_unknown_params: false
              warn_missing_types: false
            filters: ["!^_"]
            members_order: source
            heading_level: 2
            show_source: false
            show_root_heading: true
            show_root_toc_entry: false
            show_submodules: false
            separate_signature: true
            show_signature_annotations: true
            merge_init_into_class: true

nav:
  - Home: index.md
  - Conventions: conventions.md
  - Which solver for which scene: solvers.md
  - How-to:
      - Custom torques: custom_torque.md
      - Rotation inside your own loop: stepper.md
      - Identifying inertia and torques: fitting.md
      - Coming from scipy or jaxlie: rotation.md
      - The spinax command and files: command.md
      - Errors and bad input: errors.md
      - Many devices: multi_device.md
  - Notebooks:
      - Quickstart: notebooks/quickstart.ipynb
      - The lecture's examples: notebooks/lecture_examples.ipynb
      - Gimbal lock: notebooks/gimbal_lock.ipynb
      - The tennis racket: notebooks/tennis_racket.ipynb
      - Work and precision: notebooks/work_precision.ipynb
      - Identifying inertia: notebooks/identify_inertia.ipynb
      - Rotation inside your own loop: notebooks/dem_loop.ipynb
  - Benchmarks:
      - Speed and accuracy: benchmarks.md
      - Speed in brief: speed.md
      - What was measured: measured.md
      - The del Valle et al. cylinder: del_valle.md
  - Background:
      - The lecture's worked examples: lecture.md
      - Derivations: derivations.md
  # One line per module: docs/api_pages.py writes each page (`::: module`) from this list.
  - API reference:
      - spinax: api/spinax.md
      - spinax.quaternion: api/spinax.quaternion.md
      - spinax.matrix: api/spinax.matrix.md
      - spinax.euler: api/spinax.euler.md
      - spinax.special: api/spinax.special.md
      - spinax.models: api/spinax.models.md
      - spinax.dynamics: api/spinax.dynamics.md
      - spinax.solvers: api/spinax.solvers.md
      - spinax.exact: api/spinax.exact.md
      - spinax.analysis: api/spinax.analysis.md
      - spinax.fit: api/spinax.fit.md
      - spinax.io: api/spinax.io.md
      - spinax.plot: api/spinax.plot.md
      - spinax.scenes: api/spinax.scenes.md
      - spinax.bench: api/spinax.bench.md
