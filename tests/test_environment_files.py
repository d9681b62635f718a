"""pyproject.toml, requirements.txt and environment.yml list the same packages and versions."""

import re
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python 3.11+; the check needs no 3.10 run

ROOT = Path(__file__).resolve().parents[1]


def _pyproject():
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return data["dependencies"], data["optional-dependencies"]["dev"]


def _norm(spec):
    return re.sub(r"\s+", "", spec).lower()


def test_requirements_txt_is_the_runtime_dependencies():
    runtime, _ = _pyproject()
    lines = [ln.strip() for ln in (ROOT / "requirements.txt").read_text().splitlines()
             if ln.strip() and not ln.startswith("#")]
    assert sorted(map(_norm, lines)) == sorted(map(_norm, runtime))


def test_environment_yml_has_runtime_and_dev_dependencies():
    runtime, dev = _pyproject()
    text = (ROOT / "environment.yml").read_text()
    assert "conda-forge" in text
    listed = {_norm(m) for m in re.findall(r"^\s*-\s*([A-Za-z0-9_.-]+[<>=!~][^\s#]*)", text, re.M)}
    missing = [d for d in runtime + dev if _norm(d) not in listed]
    assert not missing, missing


@pytest.mark.parametrize("version", ["3.10"])
def test_python_floor_matches(version):
    text = (ROOT / "pyproject.toml").read_text()
    assert f'requires-python = ">={version}"' in text
    assert f"python>={version}" in (ROOT / "environment.yml").read_text()
