# conda env create -f environment.yml && conda activate orientlab && pip install -e '.[dev]'
# Keep in step with pyproject.toml (runtime dependencies and the dev extra).
name: orientlab
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - pip
  - numpy>=1.24
  - sympy>=1.12
  - matplotlib>=3.7
  - jupyterlab>=4.0
  - ipykernel>=6.25
  - ipywidgets>=8.0
  - nbformat>=5.9
  - nbclient>=0.8
  # dev / test tools
  - pytest>=7.4
  - nbval>=0.11
  - hypothesis>=6.80
  - ruff>=0.5
  - scipy>=1.11
  - transforms3d>=0.4.1
  - playwright>=1.40
