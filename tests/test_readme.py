"""The README: its length, its set-up commands, and each Python block run alone, checked against
what the README says it prints."""

import contextlib
import io
import pathlib
import re

import jax
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"^```python\n(.*?)^```\n(.*?)(?=^```|\Z)", README, re.S | re.M)


def _stated(after: str) -> str:
    """What the text after a block says it prints: ``It prints `...` ``."""
    found = re.search(r"It prints `([^`]+)`", after)
    assert found, "each README block is followed by 'It prints `...`'"
    return found.group(1)


def _run_alone(code: str) -> tuple[str, dict]:
    """Run one block in a fresh namespace with JAX's default promotion rules (the test suite's
    are stricter than a user's), and return what it printed and its namespace."""
    namespace: dict = {"__name__": "readme_block"}
    out = io.StringIO()
    with (
        contextlib.redirect_stdout(out),
        jax.numpy_dtype_promotion("standard"),
        jax.numpy_rank_promotion("allow"),
    ):
        exec(compile(code, "README.md", "exec"), namespace)
    return out.getvalue(), namespace


def test_readme_is_short_and_has_the_ci_test_command():
    assert len(README.splitlines()) <= 150
    lines = (ROOT / ".ci" / "run").read_text().splitlines()
    (ci_command,) = [line for line in lines if line.startswith("python3 -m venv .venv &&")]
    assert f"```bash\n{ci_command}\n```" in README  # .ci/run runs the README's, word for word
    demo = ci_command.replace('".[test]" && python -m pytest -n 2', '".[plot]" && spinax demo')
    assert demo != ci_command and f"```bash\n{demo}\n```" in README


def test_readme_has_the_two_python_blocks():
    assert len(BLOCKS) == 2


def test_first_run_prints_what_the_readme_says():
    code, after = BLOCKS[0]
    printed, _ = _run_alone(code)
    stated = _stated(after)
    pattern = r"exact free motion \| RKMK4 max angle error (\S+)"
    got, claim = re.fullmatch(pattern, printed.strip()), re.fullmatch(pattern, stated)
    assert got and claim, (printed, stated)
    # The README gives five digits and says the rest depend on rounding.
    np.testing.assert_allclose(float(got.group(1)), float(claim.group(1)), rtol=1e-4)


def _gradient_block() -> tuple[np.ndarray, dict]:
    code, after = BLOCKS[1]
    printed, namespace = _run_alone(code)
    grad = np.array(printed.strip(" []\n").split(), dtype=float)
    stated = np.array(_stated(after).strip("[]").split(), dtype=float)
    np.testing.assert_allclose(grad, stated, rtol=1e-6, atol=1e-9)  # 6 printed digits
    return grad, namespace


def test_gradient_prints_what_the_readme_says():
    _gradient_block()


@pytest.mark.slow  # a second compilation (the forward loss), ~20 s on 2 shared cores
def test_gradient_matches_central_differences_as_the_readme_says():
    grad, namespace = _gradient_block()
    loss, moments, h = namespace["loss"], np.array([1.0, 2.0, 2.5]), 1e-5
    with jax.numpy_dtype_promotion("standard"):
        central = [(loss(moments + h * e) - loss(moments - h * e)) / (2 * h) for e in np.eye(3)]
    np.testing.assert_allclose(grad, np.array(central), rtol=0, atol=1e-8)  # the README's 1e-8
