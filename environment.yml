# conda env create -f environment.yml && conda activate orientlab
# Python from conda-forge; every package at the exact version of the lock (requirements.txt,
# the versions `make test` passed with), installed by pip inside the environment.
name: orientlab
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - pip
  - pip:
      - -c requirements.txt
      - -e .[lab,dev]
