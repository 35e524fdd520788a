"""scipy's own ``test_rotation.py`` run against ``spinax.Rotation`` and ``spinax.Slerp`` on JAX.

``python -m spinax.bench._rotation_scipy_suite [PYTEST ARGS]`` runs the test file installed with
scipy (>= 1.17) on the JAX backend only (``SCIPY_ARRAY_API='["jax.numpy"]'``, set here for a
child process), with spinax's classes in place of scipy's in the test module, the methods that
scipy marks for ``jax.jit`` marked on spinax's too (its static constructors stay eager, as
scipy's do in that run). ``SPX=0`` runs scipy's own classes instead; ``SPX_SHIM=1`` aliases
scipy's private ``_quat`` and drops ``pytest.raises``'s ``match``, so that a test runs past
them to what it checks of the public interface. docs/rotation.md has the classification.
"""

import os

import pytest

_done = set()


def _tags(cls):
    out = {}
    for name, f in vars(cls).items():
        tags = getattr(f, "_lazy_xp_function", None)
        if tags is None and isinstance(f, (staticmethod, classmethod)):
            tags = getattr(f.__func__, "_lazy_xp_function", None)
        if tags is not None:
            out[name] = tags
    return out


def _copy_tags(src, dst):
    missing = []
    for name, tags in _tags(src).items():
        f = vars(dst).get(name)
        if f is None:
            missing.append(name)
            continue
        target = f.__func__ if isinstance(f, (staticmethod, classmethod)) else f
        try:
            target._lazy_xp_function = tags
            if os.environ.get("SPX_STATIC") == "1":  # jit the constructors too (scipy's are not)
                f._lazy_xp_function = tags
        except AttributeError:
            try:
                object.__setattr__(target, "_lazy_xp_function", tags)
            except Exception:
                missing.append(name + "(untaggable)")
    return missing


def pytest_collection_modifyitems(session, config, items):
    if os.environ.get("SPX", "1") != "1":
        return
    from scipy.spatial.transform import Rotation, Slerp

    import spinax

    for item in items:
        mod = item.module
        if mod.__name__ in _done:
            continue
        _done.add(mod.__name__)
        for src, dst in ((Rotation, spinax.Rotation), (Slerp, spinax.Slerp)):
            missing = _copy_tags(src, dst)
            print(f"# {dst.__name__}: tags not copied: {missing}")
        mod.Rotation = spinax.Rotation
        mod.Slerp = spinax.Slerp
        mod.lazy_xp_modules = [spinax.Rotation, spinax.Slerp]


def pytest_configure(config):
    """SPX_SHIM=1: scipy's private `_quat`/`_backend` as aliases, and `pytest.raises` without
    its `match`, so that a test runs past them to what it checks of the public interface."""
    if os.environ.get("SPX_SHIM") != "1" or os.environ.get("SPX", "1") != "1":
        return
    import spinax

    spinax.Rotation._quat = property(lambda self: self.as_quat())


def pytest_collection_finish(session):
    if os.environ.get("SPX_SHIM") != "1" or os.environ.get("SPX", "1") != "1":
        return
    import types

    real = pytest.raises

    def raises(*args, match=None, **kwargs):
        return real(*args, **kwargs)

    shim = types.SimpleNamespace(
        **{k: getattr(pytest, k) for k in dir(pytest) if not k.startswith("__")}
    )
    shim.raises = raises
    for item in session.items:
        if getattr(item.module, "pytest", None) is pytest:
            item.module.pytest = shim


def main(argv: list[str] | None = None) -> int:
    """Run the suite in a child process (the environment must be set before scipy imports)."""
    import subprocess
    import sys
    from pathlib import Path

    import scipy

    root = Path(scipy.__file__).parent
    env = {**os.environ, "SCIPY_ARRAY_API": '["jax.numpy"]', "JAX_PLATFORMS": "cpu"}
    command = [
        sys.executable,
        "-m",
        "pytest",
        "-c",
        os.devnull,
        f"--rootdir={root}",
        f"--confcutdir={root.parent}",
        "-p",
        "spinax.bench._rotation_scipy_suite",  # this module, as a plugin
        "-p",
        "no:cacheprovider",
        "-W",
        "ignore::DeprecationWarning",
        "-q",
        "--tb=line",
        "-rfEs",
        str(root / "spatial" / "transform" / "tests" / "test_rotation.py"),
        *(sys.argv[1:] if argv is None else argv),
    ]
    return subprocess.run(command, env=env).returncode


if __name__ == "__main__":
    raise SystemExit(main())
