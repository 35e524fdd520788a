"""The install extras and CI: a light test install, jax-md and the docs in their own extras."""

import pathlib
import re
import tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXTRAS = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]


def _names(requirements):
    return {re.match(r"[A-Za-z0-9_.-]+", r).group(0).lower() for r in requirements}


def test_the_test_extra_does_not_pull_in_jax_md():
    """jax-md brings flax, pymatgen, tensorstore and google-cloud-storage: most of the install."""
    assert "jax-md" not in _names(EXTRAS["test"])
    assert _names(EXTRAS["jaxmd"]) == {"jax-md"}


def test_docs_extra_and_ci_build_the_site_strictly():
    assert {"mkdocs-material", "mkdocstrings", "mkdocs-jupyter"} <= _names(EXTRAS["docs"])
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install --quiet ".[docs]"' in ci and "mkdocs build --strict" in ci
