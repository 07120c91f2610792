site_name: pycal
site_description: Calibrate a bonded-particle model of concrete from a Brazilian splitting test, with LAMMPS
docs_dir: docs
site_dir: site
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - How-to: howto.md
  - Reference: reference.md
  - Study-file reference: study-file.md
  - The model: model.md
  - The calibration: calibration.md
  - Measurements: measurements.md
  - Known limits: limits.md
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
