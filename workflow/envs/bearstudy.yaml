# The software every rule runs with, for `snakemake --use-conda` (or a container built from it).
# Locally, `bash run.sh reproduce` uses the project's .venv instead and ignores this file.
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - pip
  - pip:
      - -e ../..
