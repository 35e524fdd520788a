"""The documentation: every Python block of a page runs, in order, in one namespace; the API
reference shows every public name."""

import importlib
import importlib.util
import pathlib
import re
import types
import zlib

import jax
import pytest

import spinax

DOCS = pathlib.Path(__file__).resolve().parent.parent / "docs"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def _run_blocks(page):
    blocks = BLOCK.findall((DOCS / page).read_text())
    assert blocks
    namespace: dict = {"__name__": f"docs_{page}"}
    # A reader's JAX has the default promotion rules (the suite's conftest makes them strict).
    with jax.numpy_dtype_promotion("standard"), jax.numpy_rank_promotion("allow"):
        for block in blocks:
            exec(compile(block, f"docs/{page}", "exec"), namespace)


def test_conventions_page_runs():
    _run_blocks("conventions.md")


def test_solvers_page_runs():
    """The page's diffeqsolve call runs pasted alone."""
    _run_blocks("solvers.md")


def test_stepper_how_to_runs():  # one compilation of a 1,000-step scan, ~4 s
    _run_blocks("stepper.md")


@pytest.mark.slow  # five compilations of integrate (one per torque law), ~20 s on 2 idle cores
def test_custom_torque_how_to_runs():
    _run_blocks("custom_torque.md")


def _api_module():
    spec = importlib.util.spec_from_file_location("api_pages", DOCS / "api_pages.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _api_pages():
    return _api_module().PAGES


def _public_names() -> list[str]:
    """``spinax.X`` for X in ``spinax.__all__``, and ``spinax.m.X`` for each public module m."""
    names = [f"spinax.{name}" for name in spinax.__all__]
    for module in spinax._SUBMODULES:
        public = importlib.import_module(f"spinax.{module}").__all__
        names += [f"spinax.{module}.{name}" for name in public]
    return names


def _resolve(path: str):
    module, _, name = path.rpartition(".")
    try:
        return importlib.import_module(path)
    except ModuleNotFoundError:
        return getattr(importlib.import_module(module), name)


def test_api_nav_lists_every_generated_page_in_order():
    text = (DOCS.parent / "mkdocs.yml").read_text()
    section = text[text.index("  - API reference:\n") :]
    nav = re.findall(r"^      - [^:]+: (api/\S+\.md)$", section, re.M)
    assert nav == [*_api_pages(), "api/spinax.md"]
    assert nav[:3] == ["api/integrate.md", "api/state.md", "api/rigid_body.md"]


def test_every_public_name_is_in_the_api_reference():
    """Each name of ``spinax.__all__`` and of each public module's ``__all__`` is rendered on an
    API page, under its own path or as the same object under its home module's."""
    shown_paths, shown_objects = set(), []
    for _title, _intro, entries in _api_pages().values():
        for path, members in entries:
            obj = _resolve(path)  # a typo in PAGES fails here
            shown_paths.add(path)
            shown_objects.append(obj)
            if isinstance(obj, types.ModuleType):
                for name in obj.__all__ if members is None else members:
                    assert name in obj.__all__, f"{path}.{name} is not public"
                    shown_paths.add(f"{path}.{name}")
                    shown_objects.append(getattr(obj, name))
    namespace_page = _api_module().namespace_page()
    missing = []
    for path in _public_names():
        if path == "spinax.__version__":
            assert "`spinax.__version__`" in namespace_page
        elif path not in shown_paths and not any(_resolve(path) is o for o in shown_objects):
            missing.append(path)
    assert not missing, f"not in the API reference: {missing}"
    for name in spinax.__all__:  # the namespace page lists every top-level name
        assert f"`spinax.{name}`" in namespace_page, name


def _site_is_current() -> bool:
    """A site built (``mkdocs build``) after the last change of the nav or of the API pages."""
    inventory = DOCS.parent / "site" / "objects.inv"
    sources = [DOCS.parent / "mkdocs.yml", DOCS / "api_pages.py"]
    return inventory.exists() and all(
        inventory.stat().st_mtime >= s.stat().st_mtime for s in sources
    )


@pytest.mark.skipif(not _site_is_current(), reason="no current built site (mkdocs build)")
def test_every_public_name_has_an_entry_in_the_built_site():
    """In the site that ``mkdocs build`` wrote (``.ci/run`` builds it before the tests): every
    public name has an anchor (mkdocstrings leaves out names it cannot render, such as a
    constant without a docstring)."""
    raw = (DOCS.parent / "site" / "objects.inv").read_bytes().split(b"\n", 4)[4]
    anchors = {line.split(" ", 1)[0] for line in zlib.decompress(raw).decode().splitlines()}
    missing = []
    for path in _public_names():
        if path == "spinax.__version__" or path in anchors:
            continue
        obj, name = _resolve(path), path.rsplit(".", 1)[1]
        if not any(_resolves_to(a, obj) for a in anchors if a.endswith("." + name)):
            missing.append(path)
    assert not missing, f"no anchor in the built site: {missing}"


def _resolves_to(path: str, obj) -> bool:
    try:
        return _resolve(path) is obj
    except (ImportError, AttributeError):
        return False


def _site_docstrings():
    pytest.importorskip("griffe")  # the [docs] extra
    spec = importlib.util.spec_from_file_location("site_docs", DOCS / "griffe_docstrings.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_site_docstrings_split_parameters_and_keep_the_rest():
    split = _site_docstrings().split_parameter_lines
    text = "Args:\n    t0, t1: start and end\n        times.\n    dt0: a step.\n\n"
    text += "Returns:\n    x, y: z"
    assert split(text) == (
        "Args:\n    t0: start and end\n        times.\n    t1: start and end\n        times.\n"
        "    dt0: a step.\n\nReturns:\n    x, y: z"
    )


def test_site_docstrings_roles_and_formulas():
    module = _site_docstrings()
    assert module.without_roles(":func:`spinax.euler.to_matrix` and :attr:`quaternion`") == (
        "[`spinax.euler.to_matrix`][spinax.euler.to_matrix] and `quaternion`"
    )
    assert module.with_formulas("``q_{n+1} = q_n ⊗ Exp(h\n    ω_{n+½})``") == (
        "$q_{n+1} = q_n ⊗ \\operatorname{Exp}(h ω_{n+½})$"
    )
    code = "``{prefix}_{k:05d}.vtk``"
    assert module.with_formulas(code) == code  # a format string stays code
