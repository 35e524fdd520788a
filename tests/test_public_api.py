"""The public namespace: ``__all__`` in every public module, lazy ``spinax.plot``/``scenes``."""

import importlib
import inspect
import subprocess
import sys
import types

import pytest

import spinax

PUBLIC_MODULES = ["spinax"] + [f"spinax.{name}" for name in spinax._SUBMODULES]
# Modules whose functions sit next to imported helpers (analysis), or that re-export the
# algebra's (spinax._algebra): no helper may show.
FLAT_MODULES = ["spinax.analysis", "spinax.euler", "spinax.matrix", "spinax.quaternion"]
HELPERS = {"jax", "jnp", "lax", "functools", "math", "check_last_axis", "safe_norm", "Array"}


def _defined_here(module: types.ModuleType, obj: object) -> bool:
    """Whether a public function or class comes from the module itself or its private files."""
    origin = getattr(obj, "__module__", None) or ""
    here = origin == module.__name__ or origin.startswith(module.__name__ + "._")
    return callable(obj) and here


@pytest.mark.parametrize("name", PUBLIC_MODULES)
def test_all_lists_the_public_names_and_nothing_else(name):
    module = importlib.import_module(name)
    public = set(module.__all__)
    assert len(public) == len(module.__all__), "duplicates in __all__"
    assert not public & HELPERS
    for attr in public:
        obj = getattr(module, attr)  # every listed name resolves (lazy ones too)
        if isinstance(obj, types.ModuleType):
            assert obj.__name__.startswith("spinax.")
        elif callable(obj):
            assert inspect.getdoc(obj), f"{name}.{attr} has no docstring"
    # Everything the module defines publicly is listed.
    for attr, obj in vars(module).items():
        if not attr.startswith("_") and _defined_here(module, obj):
            assert attr in public, f"{name}.{attr} is missing from __all__"


@pytest.mark.parametrize("name", FLAT_MODULES)
def test_dir_shows_only_the_public_names(name):
    module = importlib.import_module(name)
    assert [n for n in dir(module) if not n.startswith("__")] == sorted(module.__all__)
    star: dict = {}
    exec(f"from {name} import *", star)
    assert not set(star) & HELPERS


def test_plot_and_scenes_are_attributes_after_import_spinax_and_load_lazily():
    """In a fresh interpreter: ``import spinax`` loads neither (nor matplotlib) until used."""
    code = (
        "import sys, spinax\n"
        "assert 'spinax.plot' not in sys.modules and 'spinax.scenes' not in sys.modules\n"
        "assert 'matplotlib' not in sys.modules\n"
        "assert {'plot', 'scenes', 'bench'} <= set(dir(spinax))\n"
        "assert callable(spinax.plot.triads) and callable(spinax.scenes.heavy_top)\n"
        "assert callable(spinax.bench.main)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_unknown_attribute_is_still_an_attribute_error():
    with pytest.raises(AttributeError, match="'spinax' has no attribute 'plots'"):
        spinax.plots  # noqa: B018


def test_the_lazy_names_are_the_static_imports():
    """``spinax._NAMES`` is read from the ``TYPE_CHECKING`` imports line by line: every import
    there (however formatted) is found, with its module."""
    import ast

    tree = ast.parse(open(spinax.__file__, encoding="utf-8").read())
    block = next(
        n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING"
    )
    static = {a.asname: "." * n.level + (n.module or "") for n in block.body for a in n.names}
    assert all(a.asname == a.name for n in block.body for a in n.names)
    assert static == {**dict.fromkeys(spinax._SUBMODULES, "."), **spinax._NAMES}
    assert spinax.__all__ == ["__version__", *static]
