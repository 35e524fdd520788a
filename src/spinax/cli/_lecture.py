"""``spinax lecture``: the lecture's eight worked examples (docs/lecture.md), computed with spinax.

Each example prints what the lecture asks for, computed by the library (nothing is typed in
but the inputs), in spinax's conventions: ``R = R^GB`` (the lecture's direction-cosine matrix
``R^BG`` is ``R.T``), ``q = q^GB`` scalar first, body-frame ω.
"""

import math

import numpy as np


def _fmt(x) -> str:
    x = np.asarray(x, dtype=float)
    x = np.where(np.abs(x) < 1e-14, 0.0, x)  # print exact zeros as 0, not ±1e-17
    text = np.array2string(x, separator=", ", formatter={"float_kind": lambda v: f"{v:.4g}"})
    return text.replace("\n", "")


def examples() -> list[tuple[str, list[str]]]:
    """``(title, result lines)`` for each worked example."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from .. import PrincipalMoments, euler, euler_equations, matrix, quaternion

    deg = jnp.deg2rad
    ex, ey, ez = jnp.eye(3)
    out = []

    R = matrix.from_body_axes(ey, ez, ex)
    out.append(
        (
            "Direction cosines: body axes e_x^B = e_y^G, e_y^B = e_z^G, e_z^B = e_x^G",
            [f"R^BG = R.T = {_fmt(R.T)}", f"v^B = (0, 1, 0) is v^G = {_fmt(R @ ey)}"],
        )
    )

    a, b = deg(jnp.array([135.0, 135, 135])), deg(jnp.array([-45.0, 45, -45]))
    Ra, Rb = euler.to_matrix(a, "1-2-3"), euler.to_matrix(b, "1-2-3")
    out.append(
        (
            "Euler 1-2-3 angles are not unique: (135°, 135°, 135°) and (−45°, 45°, −45°)",
            [
                f"max |R(135,135,135) − R(−45,45,−45)| = {float(jnp.max(jnp.abs(Ra - Rb))):.1e}",
                f"from_matrix gives {_fmt(jnp.rad2deg(euler.from_matrix(Ra, '1-2-3')))} degrees",
            ],
        )
    )

    R = euler.to_matrix(deg(jnp.array([90.0, 90, 0])), "1-2-3")
    out.append(
        (
            "Euler 1-2-3 angles (90°, 90°, 0°) from A to B",
            [f"R^BA = R.T = {_fmt(R.T)}", f"v^B = (0, 1, 0) is v^A = {_fmt(R @ ey)}"],
        )
    )

    angles = jnp.array([0.3, 0.4, 0.5])
    rates = jnp.array([1.0, 2.0, 3.0])
    _, xi, lam = angles
    c, s = jnp.cos, jnp.sin
    by_hand = (
        jnp.array([[c(xi) * c(lam), s(lam), 0], [-c(xi) * s(lam), c(lam), 0], [s(xi), 0, 1]])
        @ rates
    )
    locked = euler.gimbal_lock(jnp.array([[0.3, jnp.pi / 3, 0.5], [0.3, jnp.pi / 2, 0.5]]), "1-2-3")
    out.append(
        (
            "Euler 1-2-3 rates: ω^B = [[cξcλ, sλ, 0], [−cξsλ, cλ, 0], [sξ, 0, 1]] (η̇, ξ̇, λ̇)",
            [
                f"angles (0.3, 0.4, 0.5) rad, rates (1, 2, 3) rad/s: ω^B = "
                f"{_fmt(euler.rates_to_omega(angles, rates, '1-2-3'))}",
                f"the lecture's matrix gives {_fmt(by_hand)}",
                f"gimbal lock at ξ = 60°: {bool(locked[0])}, at ξ = 90°: {bool(locked[1])}",
            ],
        )
    )

    q = quaternion.from_axis_angle(ey, jnp.pi / 2)
    out.append(
        (
            "Rotate v = (1, 0, 0) by 90° about y",
            [
                f"q = {_fmt(q)}",
                f"v' = {_fmt(quaternion.rotate(q, ex))}",
                f"R = {_fmt(quaternion.to_matrix(q))}",
            ],
        )
    )

    q = quaternion.from_axis_angle(ex, jnp.pi)
    out.append(
        (
            "Change of frame: B is G rotated 180° about x",
            [
                f"q^GB = {_fmt(q)}",
                f"v^G = (0, 1, 0) is v^B = {_fmt(quaternion.rotate(quaternion.conjugate(q), ey))}",
            ],
        )
    )

    r = 1 / math.sqrt(2)
    q = jnp.array([0.0, r, 0, r])
    wrong = quaternion.multiply(jnp.array([0.0, 0, 0, 0.5]), q)
    out.append(
        (
            "Quaternion rate: q^GB = (0, 1/√2, 0, 1/√2), ω^B = (0, 0, 1)",
            [
                f"q̇ = ½ q ⊗ [0, ω^B] = {_fmt(quaternion.kinematics(q, ez))}",
                f"erratum: the lecture's answer {_fmt(wrong)} is [0, ½ω^B] ⊗ q, the wrong order "
                f"(the body spins about global x: ω^G = {_fmt(quaternion.rotate(q, ez))})",
            ],
        )
    )

    moments = jnp.array([1.0, 2.0, 3.0])
    omega, torque = jnp.array([0.5, -1.0, 2.0]), jnp.array([0.1, 0.2, 0.3])
    _, wy, wz = omega
    by_hand = (torque[0] + wy * wz * (moments[1] - moments[2])) / moments[0]
    out.append(
        (
            "Euler's equations in components: ω̇_x = [T_x + ω_y ω_z (I_yy − I_zz)] / I_xx",
            [
                "I = diag(1, 2, 3), ω^B = (0.5, −1, 2), T^B = (0.1, 0.2, 0.3): ω̇^B = "
                f"{_fmt(euler_equations(PrincipalMoments(moments), omega, torque))}",
                f"the component formula gives ω̇_x = {float(by_hand):.4f}",
            ],
        )
    )
    return out


def run_lecture() -> int:
    """The ``spinax lecture`` command; returns the exit status."""
    print("The lecture's worked examples, computed with spinax (q = q^GB scalar first, R = R^GB)")
    for k, (title, lines) in enumerate(examples(), start=1):
        print(f"\n{k}. {title}")
        for line in lines:
            print(f"   {line}")
    return 0
