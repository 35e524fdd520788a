"""``spinax.Rotation`` and ``spinax.Slerp`` against scipy's, on random batches of shape (), (5,)
and (3, 2); scipy's ValueErrors; jit, vmap and grad through the Modules."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial import transform

import spinax
from spinax import Rotation, Slerp

SHAPES = [(), (5,), (3, 2)]
TOL = dict(rtol=1e-12, atol=1e-12)
RNG = np.random.default_rng(1515)
AXES = transform.Rotation.from_rotvec([0.3, -0.2, 0.5]).apply([[1.0, 0, 0], [0, 1, 0], [0.4, 0, 1]])


def pair(shape):
    """The same random rotations as scipy's and as ours (from scalar-last quaternions)."""
    quat = RNG.normal(size=(*shape, 4))
    return transform.Rotation.from_quat(quat), Rotation.from_quat(quat)


@pytest.mark.parametrize("shape", SHAPES, ids=str)
def test_conversions_match_scipy(shape):
    theirs, ours = pair(shape)
    assert ours.shape == theirs.shape and ours.single == theirs.single
    for canonical in (False, True):
        for first in (False, True):
            want = theirs.as_quat(canonical=canonical, scalar_first=first)
            np.testing.assert_allclose(ours.as_quat(canonical, scalar_first=first), want, **TOL)
    np.testing.assert_allclose(ours.as_matrix(), theirs.as_matrix(), **TOL)
    np.testing.assert_allclose(ours.as_rotvec(), theirs.as_rotvec(), **TOL)
    np.testing.assert_allclose(
        ours.as_rotvec(degrees=True), theirs.as_rotvec(degrees=True), rtol=1e-12, atol=1e-10
    )
    np.testing.assert_allclose(ours.as_mrp(), theirs.as_mrp(), **TOL)
    for seq in ("XYZ", "zxz"):
        np.testing.assert_allclose(ours.as_euler(seq), theirs.as_euler(seq), **TOL)
    np.testing.assert_allclose(ours.as_davenport(AXES, "i"), theirs.as_davenport(AXES, "i"), **TOL)
    np.testing.assert_allclose(ours.magnitude(), theirs.magnitude(), **TOL)


@pytest.mark.parametrize("shape", SHAPES, ids=str)
def test_constructors_match_scipy(shape):
    theirs, _ = pair(shape)
    R = transform.Rotation

    def same(ours, want):
        assert ours.shape == want.shape
        np.testing.assert_allclose(ours.as_matrix(), want.as_matrix(), **TOL)

    noisy = theirs.as_matrix() + 1e-4 * RNG.normal(size=(*shape, 3, 3))  # orthonormalised first
    same(Rotation.from_matrix(noisy), R.from_matrix(noisy))
    same(Rotation.from_rotvec(theirs.as_rotvec()), R.from_rotvec(theirs.as_rotvec()))
    same(
        Rotation.from_rotvec(theirs.as_rotvec(True), True),
        R.from_rotvec(theirs.as_rotvec(True), True),
    )
    same(Rotation.from_mrp(theirs.as_mrp()), R.from_mrp(theirs.as_mrp()))
    for seq in ("XYZ", "zxz", "xy", "Z"):
        angles = RNG.uniform(-3, 3, size=(*shape, len(seq)))
        same(Rotation.from_euler(seq, angles), R.from_euler(seq, angles))
    angles = RNG.uniform(-90, 90, size=(*shape, 3))
    same(
        Rotation.from_euler("YXZ", angles, degrees=True), R.from_euler("YXZ", angles, degrees=True)
    )
    same(
        Rotation.from_davenport(AXES, "e", angles, True), R.from_davenport(AXES, "e", angles, True)
    )
    quat = theirs.as_quat(scalar_first=True)
    same(Rotation.from_quat(quat, scalar_first=True), R.from_quat(quat, scalar_first=True))
    same(Rotation.identity(shape=shape), R.identity(shape=shape))


@pytest.mark.parametrize("shape", SHAPES, ids=str)
def test_algebra_matches_scipy(shape):
    theirs, ours = pair(shape)
    other_theirs, other = pair(shape)
    v = RNG.normal(size=(*shape, 3))
    for vectors in (v, v[..., :1, :] if shape else v, np.array([1.0, -2.0, 0.5])):
        for inverse in (False, True):
            want = theirs.apply(vectors, inverse=inverse)
            np.testing.assert_allclose(ours.apply(vectors, inverse=inverse), want, **TOL)
    for got, want in [
        (ours * other, theirs * other_theirs),
        (ours.inv(), theirs.inv()),
        (ours**2.5, theirs**2.5),
        (ours**-1, theirs**-1),
        (ours**0, theirs**0),
        (ours**1, theirs**1),
    ]:
        np.testing.assert_allclose(got.as_quat(canonical=True), want.as_quat(canonical=True), **TOL)
    close = other_theirs * transform.Rotation.from_rotvec(np.full((*shape, 3), 1e-3))
    # (scipy 1.17 returns shape (1,) for one rotation, against its docstring: compare raveled.)
    for got, want in [
        (ours.approx_equal(ours), theirs.approx_equal(theirs)),
        (
            other.approx_equal(Rotation.from_quat(close.as_quat()), atol=0.1, degrees=True),
            other_theirs.approx_equal(close, atol=0.1, degrees=True),
        ),
        (ours.approx_equal(other), theirs.approx_equal(other_theirs)),
    ]:
        assert got.shape == shape
        np.testing.assert_array_equal(np.ravel(got), np.ravel(want))


@pytest.mark.parametrize("shape", SHAPES[1:], ids=str)
def test_mean_matches_scipy(shape):
    centre = transform.Rotation.random(rng=RNG)
    theirs = centre * transform.Rotation.from_rotvec(0.5 * RNG.uniform(-1, 1, size=(*shape, 3)))
    ours = Rotation.from_quat(theirs.as_quat())
    weights = RNG.uniform(0.5, 2, size=shape)
    for kwargs in ({}, {"weights": weights}, {"axis": 0}, {"weights": weights, "axis": -1}):
        want = theirs.mean(**kwargs).as_quat(canonical=True)
        np.testing.assert_allclose(ours.mean(**kwargs).as_quat(canonical=True), want, **TOL)


@pytest.mark.parametrize("shape", SHAPES[:2], ids=str)
def test_reduce_matches_scipy(shape):
    theirs, ours = pair(shape)
    group = transform.Rotation.create_group("D3")
    ours_group = Rotation.from_quat(group.as_quat())
    for left, right in ((group, None), (None, group)):
        l_ours, r_ours = (None if g is None else ours_group for g in (left, right))
        want, want_left, want_right = theirs.reduce(left, right, return_indices=True)
        got, got_left, got_right = ours.reduce(l_ours, r_ours, return_indices=True)
        np.testing.assert_allclose(got.as_quat(canonical=True), want.as_quat(canonical=True), **TOL)
        for g, w in ((got_left, want_left), (got_right, want_right)):
            assert (g is None) == (w is None)
            if g is not None:
                np.testing.assert_array_equal(np.ravel(g), np.ravel(w))
    # On both sides several pairs (l, r) reach the smallest angle: compare the angle, and that
    # the result is l * p * r for the indices returned.
    got, got_left, got_right = ours.reduce(ours_group, ours_group, return_indices=True)
    np.testing.assert_allclose(got.magnitude(), theirs.reduce(group, group).magnitude(), **TOL)
    again = ours_group[got_left] * ours * ours_group[got_right]
    np.testing.assert_allclose(again.as_quat(), got.as_quat(), **TOL)


def test_container_matches_scipy():
    theirs, ours = pair((5,))
    assert len(ours) == len(theirs) == 5
    for index in (1, -1, slice(1, 4), [0, 3], np.array([True, False, True, False, True])):
        np.testing.assert_allclose(ours[index].as_quat(), theirs[index].as_quat(), **TOL)
        assert ours[index].single == theirs[index].single
    np.testing.assert_allclose([r.as_quat() for r in ours], [r.as_quat() for r in theirs], **TOL)
    both = [pair(()), pair((2,)), pair((3,))]
    got = Rotation.concatenate([o for _, o in both])
    np.testing.assert_allclose(
        got.as_quat(), transform.Rotation.concatenate([t for t, _ in both]).as_quat(), **TOL
    )
    single = pair(())[1]
    assert single.single and bool(single)
    for attempt in (lambda: len(single), lambda: single[0], lambda: iter(single)):
        with pytest.raises(TypeError):
            attempt()
    with pytest.raises(TypeError):
        Rotation.concatenate([single, 3])


def test_random_and_identity():
    r = Rotation.random(shape=(3, 2), rng=0)
    assert r.shape == (3, 2)
    np.testing.assert_allclose(np.linalg.norm(r.as_quat(), axis=-1), 1, rtol=1e-14)
    np.testing.assert_array_equal(
        Rotation.random(4, rng=7).as_quat(), Rotation.random(4, rng=7).as_quat()
    )
    # A seed or a numpy Generator draws scipy's own rotations; a JAX key, spinax's stream.
    np.testing.assert_allclose(
        Rotation.random(4, rng=7).as_quat(), transform.Rotation.random(4, rng=7).as_quat(), **TOL
    )
    np.testing.assert_array_equal(
        Rotation.random(4, rng=jax.random.key(7)).as_quat(),
        Rotation.random(4, rng=jax.random.key(7)).as_quat(),
    )
    assert Rotation.random().single and Rotation.identity(3).shape == (3,)
    np.testing.assert_array_equal(Rotation.identity().as_quat(), [0, 0, 0, 1])


def test_align_vectors_matches_scipy():
    truth = transform.Rotation.random(rng=RNG)
    b = RNG.normal(size=(6, 3))
    a = truth.apply(b) + 0.05 * RNG.normal(size=(6, 3))
    weights = RNG.uniform(0.5, 2, size=6)
    want, want_rssd, want_sensitivity = transform.Rotation.align_vectors(
        a, b, weights, return_sensitivity=True
    )
    got, rssd, sensitivity = Rotation.align_vectors(a, b, weights, return_sensitivity=True)
    np.testing.assert_allclose(got.as_quat(canonical=True), want.as_quat(canonical=True), **TOL)
    np.testing.assert_allclose(
        [rssd, *np.ravel(sensitivity)], [want_rssd, *np.ravel(want_sensitivity)], **TOL
    )
    weights[2] = np.inf
    want, want_rssd = transform.Rotation.align_vectors(a, b, weights)
    got, rssd = Rotation.align_vectors(a, b, weights)
    np.testing.assert_allclose(got.as_quat(canonical=True), want.as_quat(canonical=True), **TOL)
    np.testing.assert_allclose(rssd, want_rssd, **TOL)


def test_slerp_matches_scipy():
    times = np.array([0.0, 0.5, 2.0, 2.1, 4.0])
    theirs, ours = pair((5,))
    t = np.concatenate([times, RNG.uniform(0, 4, size=20)])
    want = transform.Slerp(times, theirs)(t).as_quat(canonical=True)
    np.testing.assert_allclose(Slerp(times, ours)(t).as_quat(canonical=True), want, **TOL)
    single = Slerp(times, ours)(1.3)
    assert single.single
    np.testing.assert_allclose(
        single.as_quat(canonical=True),
        transform.Slerp(times, theirs)(1.3).as_quat(canonical=True),
        **TOL,
    )


def bad_calls(R, S):
    """Calls that scipy rejects with ValueError, written once for both libraries."""
    good = R.from_quat(np.eye(4))
    a = np.eye(3)
    return {
        "zero quaternion": lambda: R.from_quat([0.0, 0, 0, 0]),
        "quat shape": lambda: R.from_quat([1.0, 0, 0]),
        "left-handed matrix": lambda: R.from_matrix(-np.eye(3)),
        "rotvec shape": lambda: R.from_rotvec([1.0, 0]),
        "mrp shape": lambda: R.from_mrp([1.0, 0]),
        "euler seq": lambda: R.from_euler("xyZ", [1.0, 2, 3]),
        "euler repeat": lambda: R.from_euler("xxz", [1.0, 2, 3]),
        "euler angles": lambda: R.from_euler("xyz", [1.0, 2]),
        "as_euler seq": lambda: good.as_euler("xy"),
        "davenport order": lambda: R.from_davenport(np.eye(3), "x", [1.0, 2, 3]),
        "davenport axes": lambda: R.from_davenport([[1.0, 0, 0], [1, 1, 0]], "e", [1.0, 2]),
        "as_davenport axes": lambda: good.as_davenport([[1.0, 0, 0], [1, 1, 0], [0, 0, 1]], "e"),
        "apply shapes": lambda: good.apply(np.ones((3, 3))),
        "mul shapes": lambda: good * R.from_quat(np.ones((3, 4))),
        "pow array": lambda: good ** np.array([1.0, 2.0]),
        "approx_equal shapes": lambda: good.approx_equal(R.from_quat(np.ones((3, 4)))),
        "mean weights": lambda: good.mean([1.0, -1, 1, 1]),
        "mean axis": lambda: good.mean(axis=1),
        "identity num and shape": lambda: R.identity(2, shape=(2,)),
        "random num and shape": lambda: R.random(2, 0, shape=(2,)),
        "align negative": lambda: R.align_vectors(a, a, [1.0, -1, 1]),
        "align two infinite": lambda: R.align_vectors(a, a, [np.inf, np.inf, 1]),
        "align shapes": lambda: R.align_vectors(a, a[:2]),
        "align sensitivity": lambda: R.align_vectors(a, a, [np.inf, 1, 1], return_sensitivity=True),
        "align zero primary": lambda: R.align_vectors([0.0, 0, 0], [1.0, 0, 0]),
        "slerp one rotation": lambda: S([0.0], good[:1]),
        "slerp times": lambda: S([0.0, 1, 1, 2], good),
        "slerp time count": lambda: S([0.0, 1], good),
        "slerp outside": lambda: S([0.0, 1, 2, 3], good)(4.0),
    }


@pytest.mark.parametrize("name", bad_calls(transform.Rotation, transform.Slerp))
def test_value_errors_where_scipy_raises(name):
    with pytest.raises(ValueError):
        bad_calls(transform.Rotation, transform.Slerp)[name]()
    with pytest.raises(ValueError):
        bad_calls(Rotation, Slerp)[name]()


def test_jit_vmap_grad_through_rotation():
    ours = Rotation.random(5, rng=3)
    vectors = jnp.asarray(RNG.normal(size=(5, 3)))

    @jax.jit
    def turn(r: Rotation, v):
        return (r * r.inv() * r).apply(v)

    np.testing.assert_allclose(turn(ours, vectors), ours.apply(vectors), rtol=1e-13, atol=1e-14)
    per_body = jax.vmap(lambda r, v: r.apply(v))(ours, vectors)
    np.testing.assert_allclose(per_body, ours.apply(vectors), rtol=1e-13, atol=1e-14)
    seen = []
    jax.vmap(lambda r: seen.append(r.single) or r.quaternion)(ours)
    assert seen == [True]

    def loss(rotvec):
        r = Rotation.from_rotvec(rotvec)
        return jnp.sum(r.apply(vectors) ** 2) + jnp.sum(r.magnitude())

    # Angles in (0.1, 3) < π, whatever the module's generator drew before (xdist's order).
    rng = np.random.default_rng(2)
    axes = rng.normal(size=(5, 3))
    rotvec = jnp.asarray(
        axes / np.linalg.norm(axes, axis=-1, keepdims=True) * rng.uniform(0.1, 3, (5, 1))
    )
    grad = jax.grad(loss)(rotvec)
    # |R v|² does not depend on R; the magnitude is |r| below π, so d|r|/dr = r/|r|.
    np.testing.assert_allclose(
        grad, rotvec / jnp.linalg.norm(rotvec, axis=-1, keepdims=True), rtol=1e-10
    )
    slerp = Slerp(jnp.arange(5.0), ours)
    assert np.all(np.isfinite(jax.grad(lambda t: jnp.sum(slerp(t).as_matrix()))(1.5)))
    assert np.all(np.isnan(jax.jit(lambda q: Rotation.from_quat(q).as_quat())(jnp.zeros((2, 4)))))


def test_mean_of_one_rotation_is_itself():
    theirs, ours = pair(())
    np.testing.assert_allclose(ours.mean().as_quat(True), theirs.mean().as_quat(True), **TOL)


def test_readme_section_runs_and_matches_scipy():
    """The "Coming from scipy" page's code prints the same with either import."""
    import contextlib
    import io
    import pathlib
    import re

    section = (pathlib.Path(__file__).parents[1] / "docs" / "rotation.md").read_text()
    first, *rest = re.findall(r"```python\n(.*?)```", section, re.S)
    scipy_import = "from scipy.spatial.transform import Rotation"
    outputs = []
    for code in (first, re.sub(r"from spinax import Rotation.*", scipy_import, first)):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(code + "".join(rest if code is first else []), {})
        outputs.append(out.getvalue())
    assert outputs[1] and outputs[0].startswith(outputs[1])


def test_exported():
    assert spinax.Rotation is Rotation and spinax.Slerp is Slerp


def test_gradients_finite_at_the_identity_and_at_pi():
    """Every conversion of the hot paths has a finite gradient at θ = 0 and at exactly θ = π
    (where the axis of the logarithm and the MRP's sign switch)."""

    def total(q):
        r = Rotation.from_quat(q, scalar_first=True)
        return (
            (jnp.sum(r.as_rotvec()) + jnp.sum(r.as_mrp()) + jnp.sum(r.as_matrix()) + r.magnitude())
            + jnp.sum((r * r).as_quat())
            + jnp.sum(r.as_euler("zyz"))
        )

    grad = jax.jit(jax.grad(total))
    for q in ([1.0, 0, 0, 0], [0.0, 1, 0, 0], [0.0, 0.6, 0, 0.8], [0.3, 0.1, -0.5, 0.8]):
        assert np.all(np.isfinite(grad(jnp.asarray(q)))), q
