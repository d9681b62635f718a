"""The lock (requirements.txt) pins what pyproject.toml allows, and every install path uses it."""

import re
from importlib import metadata
from pathlib import Path

import pytest
from packaging.markers import Marker
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

tomllib = pytest.importorskip("tomllib")  # Python 3.11+; the check needs no 3.10 run

ROOT = Path(__file__).resolve().parents[1]


def _pyproject():
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = data["optional-dependencies"]
    return [Requirement(r) for r in data["dependencies"] + extras["lab"] + extras["dev"]]


def _lock() -> dict[str, str]:
    """name -> pinned version, for the rows of the lock whose marker holds on this Python."""
    pins = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        spec, _, marker = line.partition(";")
        name, sep, version = spec.strip().partition("==")
        assert sep, f"requirements.txt: {line!r} is not an exact pin (name==version)"
        if not marker.strip() or Marker(marker).evaluate():
            assert canonicalize_name(name) not in pins, f"two pins of {name} for this Python"
            pins[canonicalize_name(name)] = version.strip()
    return pins


def test_the_lock_pins_every_dependency_inside_its_range():
    pins = _lock()
    for req in _pyproject():
        name = canonicalize_name(req.name)
        assert name in pins, f"{req} is in pyproject.toml but not pinned in requirements.txt"
        assert req.specifier.contains(pins[name], prereleases=True), \
            f"requirements.txt pins {name}=={pins[name]}, outside pyproject.toml's {req}"


def test_this_environment_is_the_lock():
    """make venv installed exactly the locked versions (a path that ignores the lock fails here)."""
    pins = _lock()
    wrong = {}
    for name, version in pins.items():
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            installed = None
        if installed != version:
            wrong[name] = (version, installed)
    assert not wrong, f"locked vs installed: {wrong}"


def test_environment_yml_installs_the_lock():
    text = (ROOT / "environment.yml").read_text()
    assert "conda-forge" in text
    assert re.search(r"^\s*-\s*-c requirements\.txt\s*$", text, re.M), text
    assert re.search(r"^\s*-\s*-e \.\[lab,dev\]\s*$", text, re.M), text


def test_make_installs_the_lock():
    text = (ROOT / "Makefile").read_text()
    assert "LOCK := requirements.txt" in text
    assert text.count("-c $(LOCK) -e '.[lab,dev]'") >= 2, "both the uv and the pip path take the lock"


@pytest.mark.parametrize("version", ["3.10"])
def test_python_floor_matches(version):
    text = (ROOT / "pyproject.toml").read_text()
    assert f'requires-python = ">={version}"' in text
    assert f"python>={version}" in (ROOT / "environment.yml").read_text()
    assert f"--python-version {version}" in (ROOT / "Makefile").read_text(), \
        "the lock must be resolved for the oldest Python pyproject.toml allows"


def test_the_venv_has_compiled_bytecode():
    """Every kernel imports sympy and matplotlib: without the .pyc files an installer left out
    (uv without --compile-bytecode) each start compiles them again, 3 s instead of 1, and a
    sandboxed kernel cannot write them."""
    import importlib.util

    import matplotlib
    import sympy

    for module in (sympy, matplotlib):
        assert Path(importlib.util.cache_from_source(module.__file__)).exists(), module.__name__


def test_the_package_carries_the_lock():
    """The Gradescope bundle takes its constraints from the lock packaged with orientlab (a link
    to requirements.txt), so a bundle built from an installed orientlab pins the same versions."""
    from orientlab.grading.gradescope import LOCK

    assert LOCK.read_bytes() == (ROOT / "requirements.txt").read_bytes()
