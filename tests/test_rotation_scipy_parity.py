"""``spinax.Rotation`` and ``Slerp`` side by side with scipy's own classes on the JAX backend.

scipy (>= 1.17) runs its ``Rotation`` on JAX arrays only when ``SCIPY_ARRAY_API=1`` is set
before it is first imported, which this test process cannot promise (other modules import
scipy): the scipy side runs in a subprocess that sets it and imports this module for the
cases, so both sides run the same code. Each case returns arrays (compared to round-off) or
raises (compared by exception type). Eager calls on small arrays, plus a few under ``jit``.

Where spinax deliberately differs from scipy-jax (a concrete bad value raises scipy's NumPy
exception instead of giving NaN; a traced out-of-range index gives NaN instead of clamping),
``test_concrete_errors_as_scipy_numpy`` and ``test_traced_bad_input_is_nan_per_element``
check the rule.
"""

import math
import os
import pickle
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spinax

QUATS = np.random.default_rng(17).normal(size=(2, 3, 4))
HALF = 1 / math.sqrt(2)


def _setitem(R, S, xp):
    r = R.from_quat(xp.asarray(QUATS[0]))
    r[1:3] = R.from_quat(xp.asarray(QUATS[1, :2]))
    r[0] = R.from_quat(xp.asarray([0.0, 0, 1, 1]))
    return r.as_quat()


def _setitem_single(R, S, xp):
    r = R.from_quat(xp.asarray([0.0, 0, 0, 1]))
    r[0] = r


def _setitem_wrong_type(R, S, xp):
    r = R.from_quat(xp.asarray(QUATS[0]))
    r[0] = 1


def _chain(R, S, xp):
    qs, rs = R.random(20, rng=0), R.random(30, rng=1)
    qs, rs = R.from_quat(xp.asarray(qs.as_quat())), R.from_quat(xp.asarray(rs.as_quat()))
    for q in qs:
        rs = rs * q * rs
    return xp.linalg.vector_norm(rs.as_quat(), axis=-1)


def _slerp(R, S, xp):
    s = S(xp.asarray([0.0, 1, 3]), R.from_quat(xp.asarray(QUATS[0])))
    return s(xp.asarray([0.0, 0.5, 2.9, 3.0])).as_quat(canonical=True), s(1.5).as_quat()


def _concatenate_copies(R, S, xp):
    r = R.from_quat(xp.asarray(QUATS[0]))
    return R.concatenate(r) is not r


def _mrp_nd(R, S, xp):
    return R.from_mrp(xp.asarray(0.3 * QUATS[..., :3])).as_quat()


def _from_matrix_sign(R, S, xp):
    """The sign of the quaternion (scipy's Shepperd branch), for each largest component."""
    m = R.from_quat(xp.asarray(QUATS.reshape(-1, 4))).as_matrix()
    flips = xp.asarray(np.diag([1.0, -1, -1]))[None] @ m[:2]  # x, then y, z or w largest
    return R.from_matrix(xp.concatenate([m, flips, xp.asarray(np.eye(3))[None]])).as_quat()


def _align_vectors_sign(R, S, xp):
    b = xp.asarray(QUATS[0, :, :3])
    turned = [R.from_quat(xp.asarray(q)).apply(b) for q in QUATS.reshape(-1, 4)]
    return [R.align_vectors(a, b)[0].as_quat() for a in turned]


# name -> f(Rotation, Slerp, xp): the same code for both libraries (xp: jax.numpy).
CASES = {
    "as_matrix of a single 3-d quaternion": lambda R, S, xp: R.from_quat(
        xp.asarray([[[0.0, 0, 1, 1]]])
    ).as_matrix(),
    "as_matrix exact for square input": lambda R, S, xp: R.from_quat(
        xp.asarray([[0.0, 0, 1, 1], [0, 1, 0, 1], [0, 0, 0, 1], [0, 0, 0, -1]])
    ).as_matrix(),
    "as_matrix not normalised": lambda R, S, xp: R(
        xp.asarray([0.0, 0, 0, 2]), normalize=False
    ).as_matrix(),
    "from_quat int dtype": lambda R, S, xp: R.from_quat(xp.asarray([0, 0, 0, 1])).as_quat(),
    "from_quat wrong shape": lambda R, S, xp: R.from_quat(xp.zeros((1, 5))),
    "as_quat canonical, scalar first": lambda R, S, xp: R.from_quat(xp.asarray(QUATS)).as_quat(
        canonical=True, scalar_first=True
    ),
    "random rng": lambda R, S, xp: R.random(3, rng=1).as_quat(),
    "random Generator, shape": lambda R, S, xp: R.random(
        rng=np.random.default_rng(2), shape=(2, 3)
    ).as_quat(),
    "random random_state": lambda R, S, xp: R.random(3, random_state=0).as_quat(),
    "random shape 2.5": lambda R, S, xp: R.random(rng=0, shape=2.5),
    "random num and shape": lambda R, S, xp: R.random(3, rng=0, shape=(3,)),
    "identity shape": lambda R, S, xp: R.identity(shape=(2, 3)).as_quat(),
    "identity shape int": lambda R, S, xp: R.identity(shape=5).as_quat(),
    "identity shape 2.5": lambda R, S, xp: R.identity(shape=2.5),
    "identity num 0": lambda R, S, xp: R.identity(0).as_quat(),
    "setitem": _setitem,
    "setitem single": _setitem_single,
    "setitem wrong type": _setitem_wrong_type,
    "getitem": lambda R, S, xp: [
        R.from_quat(xp.asarray(QUATS[0]))[i].as_quat()
        for i in (1, -1, slice(0, 2), [2, 0], np.array([True, False, True]), [])
    ],
    "getitem single": lambda R, S, xp: R.from_quat(xp.asarray([0.0, 0, 0, 1]))[0],
    "len of single": lambda R, S, xp: len(R.from_quat(xp.asarray([0.0, 0, 0, 1]))),
    "len and iter, 3-d": lambda R, S, xp: [
        len(R.from_quat(xp.asarray(QUATS))),
        *[r.as_quat() for r in R.from_quat(xp.asarray(QUATS))],
    ],
    "pow": lambda R, S, xp: [
        (R.from_quat(xp.asarray(QUATS)) ** n).as_quat(canonical=True)
        for n in (2.5, -1, 0, 1, -0.5, xp.asarray([3.0]))
    ],
    "pow array": lambda R, S, xp: R.from_quat(xp.asarray(QUATS)) ** xp.asarray([1.0, 2]),
    "pow modulus": lambda R, S, xp: pow(R.from_quat(xp.asarray(QUATS)), 2, 3),
    "approx_equal": lambda R, S, xp: [
        R.from_quat(xp.asarray(QUATS[:, :1])).approx_equal(R.from_quat(xp.asarray(QUATS[0]))),
        R.from_quat(xp.asarray(QUATS[0, 0])).approx_equal(R.from_quat(xp.asarray(QUATS[0, 0]))),
        R.from_quat(xp.asarray(QUATS)).approx_equal(
            R.from_quat(xp.asarray(QUATS)) * R.from_rotvec(xp.asarray([0.0, 0, 0.01])),
            atol=1.0,
            degrees=True,
        ),
    ],
    "approx_equal shapes": lambda R, S, xp: R.from_quat(xp.asarray(QUATS)).approx_equal(
        R.from_quat(xp.asarray(QUATS[0, :2]))
    ),
    "repr": lambda R, S, xp: [
        repr(R.from_quat(xp.asarray([0.0, 0, 0, 1]))),
        repr(R.from_quat(xp.asarray([[0.0, 0, 0, 1], [1, 0, 0, 0]]))),
    ],
    "mul broadcasting": lambda R, S, xp: (
        R.from_quat(xp.asarray(QUATS[:, :1])) * R.from_quat(xp.asarray(QUATS[0]))
    ).as_quat(),
    "mul shapes": lambda R, S, xp: (
        R.from_quat(xp.asarray(QUATS)) * R.from_quat(xp.asarray(QUATS[0, :2]))
    ),
    "mul stays unit": _chain,
    "apply": lambda R, S, xp: [
        R.from_quat(xp.asarray(QUATS)).apply(xp.asarray(QUATS[0, :, :3]), inverse=inv)
        for inv in (False, True)
    ],
    "conversions, 3-d": lambda R, S, xp: [
        R.from_quat(xp.asarray(QUATS)).as_rotvec(),
        R.from_quat(xp.asarray(QUATS)).as_mrp(),
        R.from_quat(xp.asarray(QUATS)).as_euler("zyz"),
        R.from_quat(xp.asarray(QUATS)).as_euler("XYZ", degrees=True),
        R.from_quat(xp.asarray(QUATS)).magnitude(),
        R.from_quat(xp.asarray(QUATS)).inv().as_quat(),
    ],
    "from_mrp n-d": _mrp_nd,
    "from_euler n-d": lambda R, S, xp: R.from_euler("XYZ", xp.asarray(QUATS[..., :3])).as_quat(),
    "from_euler bad seq": lambda R, S, xp: R.from_euler("xyZ", xp.asarray([1.0, 2, 3])),
    "from_euler angles shape": lambda R, S, xp: R.from_euler("xyz", xp.asarray([1.0, 2])),
    "from_rotvec shape": lambda R, S, xp: R.from_rotvec(xp.asarray([1.0, 2])),
    "from_mrp shape": lambda R, S, xp: R.from_mrp(xp.asarray([[1.0, 2]])),
    "mean": lambda R, S, xp: [
        R.from_quat(xp.asarray(QUATS)).mean().as_quat(canonical=True),
        R.from_quat(xp.asarray(QUATS)).mean(axis=1).as_quat(canonical=True),
    ],
    "concatenate": lambda R, S, xp: R.concatenate(
        [R.from_quat(xp.asarray(QUATS[0, 0])), R.from_quat(xp.asarray(QUATS[0]))]
    ).as_quat(),
    "concatenate n-d": lambda R, S, xp: R.concatenate(
        [R.from_quat(xp.asarray(QUATS)), R.from_quat(xp.asarray(QUATS[:1]))]
    ).as_quat(),
    "concatenate copies": _concatenate_copies,
    "concatenate wrong type": lambda R, S, xp: R.concatenate([R.identity(2), 1]),
    "concatenate from an instance": lambda R, S, xp: (
        R.from_quat(xp.zeros((0, 4)))
        .concatenate([R.from_quat(xp.asarray(QUATS[0])), R.from_quat(xp.zeros((0, 4)))])
        .as_quat()
    ),
    "from_matrix sign": _from_matrix_sign,
    "align_vectors sign": _align_vectors_sign,
    "zero rotations": lambda R, S, xp: [
        R.from_quat(xp.zeros((0, 4))).as_matrix(),
        R.from_rotvec(xp.zeros((0, 3))).as_quat(),
    ],
    "slerp": _slerp,
    "slerp 2-d times": lambda R, S, xp: S(
        xp.asarray([[0.0, 1, 2]]), R.from_quat(xp.asarray(QUATS[0]))
    ),
    "slerp time count": lambda R, S, xp: S(xp.asarray([0.0, 1]), R.from_quat(xp.asarray(QUATS[0]))),
    "slerp one rotation": lambda R, S, xp: S(
        xp.asarray([0.0]), R.from_quat(xp.asarray(QUATS[0, :1]))
    ),
    "slerp single rotation": lambda R, S, xp: S(
        xp.asarray([0.0, 1]), R.from_quat(xp.asarray(QUATS[0, 0]))
    ),
    "slerp not a Rotation": lambda R, S, xp: S(xp.asarray([0.0, 1]), xp.asarray(QUATS[0])),
    "slerp 2-d query": lambda R, S, xp: S(
        xp.asarray([0.0, 1, 2]), R.from_quat(xp.asarray(QUATS[0]))
    )(xp.asarray([[0.5]])),
}


TRACED = (
    "zero quaternion",
    "determinant -1",
    "slerp equal times",
    "slerp outside",
    "align_vectors zero primary",
)


def _traced_cases(R, S):
    """Bad values under ``jit``: NaN in the offending element, on both sides."""
    zero = jnp.asarray([[0.0, 0, 0, 1], [0, 0, 0, 0]])
    flip = jnp.stack([jnp.eye(3), -jnp.eye(3)])
    times = jnp.asarray([0.0, 1, 1])
    keys = jnp.asarray(QUATS[0])

    def aligned(a, b):
        rotation, rssd = R.align_vectors(a, b)
        return jnp.append(rotation.as_quat(), rssd)

    return {
        "zero quaternion": jax.jit(lambda q: R.from_quat(q).as_quat())(zero),
        "determinant -1": jax.jit(lambda m: R.from_matrix(m).as_quat())(flip),
        "slerp equal times": jax.jit(lambda t, q: S(t, R.from_quat(q)).times)(times, keys),
        "align_vectors zero primary": jax.jit(aligned)(jnp.zeros((1, 3)), jnp.ones((1, 3))),
        "slerp outside": jax.jit(
            lambda t, q: S(jnp.asarray([0.0, 1, 2]), R.from_quat(q))(t).as_quat()
        )(jnp.asarray([-1.0, 0.5, 3]), keys),
    }


def run(R, S):
    """Each case's outcome: ``("ok", value)`` or ``("raises", exception type name)``."""
    outcomes = {}
    for name, case in CASES.items():
        try:
            outcomes[name] = ("ok", jax.tree.map(np.asarray, case(R, S, jnp)))
        except Exception as error:
            outcomes[name] = ("raises", type(error).__name__)
    for name, value in _traced_cases(R, S).items():
        outcomes[f"jit: {name}"] = ("ok", np.asarray(value))
    return outcomes


def _scipy_jax_main(path: str) -> None:
    """The subprocess: scipy's classes on JAX, outcomes pickled to ``path``."""
    jax.config.update("jax_enable_x64", True)
    from scipy.spatial.transform import Rotation, Slerp

    Path(path).write_bytes(pickle.dumps(run(Rotation, Slerp)))


@pytest.fixture(scope="module")
def scipy_jax(tmp_path_factory):
    scipy = pytest.importorskip("scipy")
    if tuple(int(p) for p in scipy.__version__.split(".")[:2]) < (1, 17):
        pytest.skip(f"scipy {scipy.__version__} has no JAX backend for Rotation (>= 1.17)")
    path = tmp_path_factory.mktemp("scipy_jax") / "outcomes.pkl"
    code = (
        f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
        f"import {Path(__file__).stem} as m; m._scipy_jax_main({str(path)!r})"
    )
    # scipy's eager calls compile ~800 one-operation programs; without LLVM's optimisation passes
    # that takes a quarter less time, and the results differ in round-off only (compared to 1e-12).
    flags = os.environ.get("XLA_FLAGS", "") + " --xla_backend_optimization_level=0"
    env = {**os.environ, "SCIPY_ARRAY_API": "1", "JAX_PLATFORMS": "cpu", "XLA_FLAGS": flags}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    return pickle.loads(path.read_bytes())


@pytest.fixture(scope="module")
def ours():
    return run(spinax.Rotation, spinax.Slerp)


@pytest.mark.parametrize("name", [*CASES, *(f"jit: {n}" for n in TRACED)])
def test_same_as_scipy_jax(name, scipy_jax, ours):
    want, got = scipy_jax[name], ours[name]
    assert got[0] == want[0], (got, want)
    if want[0] == "raises":
        assert got[1] == want[1]
    else:
        jax.tree.map(
            lambda g, w: (
                np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-15)
                if np.asarray(w).dtype.kind in "fc"
                else np.testing.assert_array_equal(g, w)
            ),
            got[1],
            want[1],
        )


def _numpy_cases(R, S):
    """Concrete bad values: scipy's NumPy backend raises; so does spinax, on any array."""
    three = R.from_quat(np.eye(4)[:3])
    return {
        "zero quaternion": lambda: R.from_quat([[0.0, 0, 0, 1], [0, 0, 0, 0]]),
        "NaN quaternion": lambda: R.from_quat([np.nan, 0, 0, 1]),
        "determinant -1": lambda: R.from_matrix(-np.eye(3)),
        "index 3 of 3": lambda: three[3],
        "index -4 of 3": lambda: three[-4],
        "index array": lambda: three[[0, 5]],
        "setitem out of range": lambda: three.__setitem__(3, three[0]),
        "slerp NaN time": lambda: S([0.0, 1, 2], three)(np.nan),
        "slerp equal times": lambda: S([0.0, 1, 1], three),
        "slerp decreasing times": lambda: S([0.0, 2, 1], three),
        "mean negative weight": lambda: three.mean([1.0, -1, 1]),
    }


@pytest.mark.parametrize("name", _numpy_cases(spinax.Rotation, spinax.Slerp))
def test_concrete_errors_as_scipy_numpy(name):
    from scipy.spatial.transform import Rotation, Slerp

    def raised(case):
        try:
            case()
        except Exception as error:
            return type(error)
        return None

    want = raised(_numpy_cases(Rotation, Slerp)[name])
    assert want is not None
    assert raised(_numpy_cases(spinax.Rotation, spinax.Slerp)[name]) is want
    for xp in (np, jnp):  # a concrete JAX array raises the same
        if name.startswith("zero"):
            with pytest.raises(want):
                spinax.Rotation.from_quat(xp.asarray([[0.0, 0, 0, 1], [0, 0, 0, 0]]))


def test_traced_bad_input_is_nan_per_element():
    """Under jit: a NaN input, an out-of-range index (where scipy-jax clamps) or a NaN Slerp
    time gives NaN in that element only."""
    r = spinax.Rotation.from_quat(jnp.asarray(QUATS[0]))

    @jax.jit
    def go(q, i, t):
        rot = spinax.Rotation.from_quat(q)
        return rot[i].as_quat(), spinax.Slerp(jnp.arange(3.0), rot)(t).as_quat()

    q = jnp.asarray(QUATS[0]).at[2, 1].set(jnp.nan)
    picked, slerped = go(q, jnp.asarray([0, 3, -4, 1, -1]), jnp.asarray([0.5, jnp.nan, 1.5]))
    picked, slerped = np.asarray(picked), np.asarray(slerped)
    want = r.as_quat()
    np.testing.assert_array_equal(picked[0], want[0])
    np.testing.assert_array_equal(picked[3], want[1])
    assert np.all(np.isnan(picked[[1, 2, 4]]))
    assert np.all(np.isnan(slerped[1])) and np.all(np.isnan(slerped[2]))
    assert np.all(np.isfinite(slerped[0]))
