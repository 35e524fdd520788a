"""spinax.plot: each chart draws the numbers it is given (read back from the artists), and a
missing matplotlib gives an ImportError that says how to install it."""

import itertools
import sys

import jax
import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402

import spinax  # noqa: E402
from spinax import plot  # noqa: E402

T = np.linspace(0.0, 1.0, 11)
EPS = 1e-3


def _ax(projection=None):
    return Figure().add_subplot(projection=projection)


def test_omega_draws_components_and_reference():
    omega = np.stack([np.sin(T), np.cos(T), T**2], axis=-1)
    ax = plot.omega(T, omega, reference=omega + 0.5, ax=_ax(), title="spin")
    lines = ax.get_lines()
    np.testing.assert_array_equal(lines[0].get_ydata(), np.sin(T))
    np.testing.assert_array_equal(lines[1].get_ydata(), np.sin(T) + 0.5)  # its reference
    np.testing.assert_array_equal(lines[4].get_ydata(), T**2)
    assert ax.get_title() == "spin" and ax.get_xlabel() == "t (s)"
    assert [t.get_text() for t in ax.get_legend().get_texts()][-1] == "reference"


def test_invariants_relative_drift_worst_body():
    # ω scaled by (1 + εt): E drifts by (1 + εt)² − 1 and |L| by εt, the same for every body.
    moments = np.array([1.0, 2.0, 3.0])
    omega0 = np.array([[0.3, -1.0, 2.0], [1.0, 0.0, 0.0]])
    scale = 1 + EPS * T[:, None, None] * np.array([1.0, 0.5])[None, :, None]
    states = spinax.State(np.broadcast_to([1.0, 0, 0, 0], (11, 2, 4)), omega0[None] * scale)
    ax = plot.invariants(T, states, spinax.PrincipalMoments(moments), ax=_ax())
    energy, momentum = ax.get_lines()
    np.testing.assert_allclose(energy.get_ydata()[1:], ((1 + EPS * T) ** 2 - 1)[1:], rtol=1e-9)
    np.testing.assert_allclose(momentum.get_ydata()[1:], (EPS * T)[1:], rtol=1e-9)
    assert energy.get_ydata()[0] == 1e-17  # exact conservation is floored for the log axis
    assert ax.get_yscale() == "log" and energy.get_color() == momentum.get_color()


def _arrow_tip(arrow, x0):
    """The vertex of an arrow farthest from its tail at ``(x0, 0)``."""
    xy = arrow.get_xy()
    return xy[np.argmax(np.hypot(xy[:, 0] - x0, xy[:, 1]))] - [x0, 0.0]


def test_triads_draw_the_columns_of_R():
    """Seen from above (elev 90°, azim −90°: screen right = global x, up = global y)."""
    q = spinax.quaternion.from_axis_angle(np.array([0.0, 0, 1]), np.array([0.0, np.pi / 2]))
    ax = plot.triads(np.asarray(q), times=[0.0, 1.5], ax=_ax(), elev=90.0, azim=-90.0)
    arrows = {(round(a.get_xy()[:, 0].mean() / 2.5), a.get_facecolor()): a for a in ax.patches}
    assert len(ax.patches) == 6
    red = matplotlib.colors.to_rgba("tab:red")
    # The second triad is turned 90° about z: its body x axis points along global y (up).
    np.testing.assert_allclose(_arrow_tip(arrows[(1, red)], 2.5), [0, 1], atol=1e-12)
    np.testing.assert_allclose(_arrow_tip(arrows[(0, red)], 0.0), [1, 0], atol=1e-12)
    assert [t.get_text() for t in ax.texts] == ["t = 0", "t = 1.5"]


def test_triads_lie_within_the_axes_limits():
    """No triad is clipped: every arrow of the first and last triads is inside the limits."""
    q = spinax.quaternion.random(jax.random.key(3), (6,))
    ax = plot.triads(np.asarray(q), times=np.linspace(0, 12, 6), ax=_ax())
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    points = np.concatenate([a.get_xy() for a in ax.patches])
    assert len(ax.patches) == 18
    assert np.all((points[:, 0] > x0) & (points[:, 0] < x1))
    assert np.all((points[:, 1] > y0) & (points[:, 1] < y1))
    assert all(y0 < t.get_position()[1] < y1 for t in ax.texts)


def test_polhode_draws_unit_momentum_directions():
    omega = np.stack([np.cos(T), np.sin(T), np.full_like(T, 0.2)], axis=-1)
    states = spinax.State(np.broadcast_to([1.0, 0, 0, 0], (11, 4)), omega)
    moments = np.array([1.0, 2.0, 3.0])
    ax = plot.polhode(states, spinax.PrincipalMoments(moments), ax=_ax("3d"))
    x, y, z = ax.get_lines()[0].get_data_3d()
    L = omega * moments
    np.testing.assert_allclose(np.stack([x, y, z], -1), L / np.linalg.norm(L, axis=-1)[:, None])
    assert ax.get_xlabel() == "$L_x/|L|$" and ax.get_legend() is None  # mathtext; one body
    assert list(ax.get_zticks()) == [-1, 0, 1]


def test_polhode_has_a_legend_for_several_bodies():
    omega = np.stack([np.cos(T), np.sin(T), np.full_like(T, 0.2)], axis=-1)
    states = spinax.State(np.broadcast_to([1.0, 0, 0, 0], (11, 2, 4)), np.stack([omega] * 2, 1))
    inertia = spinax.PrincipalMoments(np.array([1.0, 2.0, 3.0]))
    ax = plot.polhode(states, inertia, ax=_ax("3d"))
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["body 0", "body 1"]
    ax = plot.polhode(states, inertia, ax=_ax("3d"), labels=["flip", "spin"])
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["flip", "spin"]


def test_log_tick_labels_do_not_overlap_within_a_decade():
    """Step sizes 0.025 … 0.2 (under a decade) on a 4.5-inch panel: 3, 4, 6 × 10⁻² collided."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    figure = Figure(figsize=(4.5, 4.0), layout="constrained")
    FigureCanvasAgg(figure)
    dts = np.array([0.2, 0.1, 0.05, 0.025])
    ax = plot.stability({"RK4": (dts, dts**4)}, ax=figure.add_subplot())
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    ticks = ax.xaxis.get_major_ticks() + ax.xaxis.get_minor_ticks()
    lo, hi = ax.get_xlim()
    shown = [t.label1 for t in ticks if t.label1.get_text() and lo <= t.get_loc() <= hi]
    boxes = sorted((label.get_window_extent(renderer) for label in shown), key=lambda b: b.x0)
    assert len(boxes) >= 3  # the axis is labelled more than once
    assert all(a.x1 < b.x0 for a, b in itertools.pairwise(boxes))


def test_work_precision_and_stability_are_log_log():
    curves = {"RK4": ([1e-3, 1e-6], [1.0, 10.0]), "Spiral": ([1e-2, 1e-4], [0.5, 5.0])}
    ax = plot.work_precision(curves, ax=_ax(), title="wp")
    assert ax.get_xscale() == ax.get_yscale() == "log"
    np.testing.assert_array_equal(ax.get_lines()[1].get_xdata(), [1e-2, 1e-4])
    ax = plot.stability(curves, ax=_ax())
    assert ax.get_xlabel() == "step size dt (s)"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["RK4", "Spiral"]


def test_new_figure_when_no_axes_given():
    import matplotlib.pyplot as plt

    ax = plot.omega(T, np.zeros((11, 3)))
    assert ax.figure in map(plt.figure, plt.get_fignums())
    plt.close("all")


def test_missing_matplotlib_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    with pytest.raises(ImportError, match=r"pip install 'spinax\[plot\]'"):
        plot.omega(T, np.zeros((11, 3)))


def test_invariants_of_a_body_plot_its_total_energy():
    """A heavy top turned about x, θ(t), with ω_x = √(2(E − V)): the total energy E is exact,
    the kinetic energy is not. With the body its drift is round-off; with the inertia alone
    the chart shows the kinetic energy's drift, |K(t) − K(0)| / K(0)."""
    mass, height, energy = 2.0, 0.5, 20.0
    theta = 0.3 * T
    potential = mass * 9.81 * height * np.cos(theta)
    w = np.sqrt(2 * (energy - potential))  # I_xx = 1
    q = np.stack([np.cos(theta / 2), np.sin(theta / 2), 0 * T, 0 * T], axis=-1)
    states = spinax.State(q, np.stack([w, 0 * T, 0 * T], axis=-1))
    moments = spinax.PrincipalMoments(np.array([1.0, 2.0, 3.0]))
    body = spinax.RigidBody(moments, spinax.Gravity(mass, np.array([0.0, 0.0, height])))
    total, _ = plot.invariants(T, states, body, ax=_ax()).get_lines()
    assert total.get_label() == "energy" and np.all(total.get_ydata() < 1e-14)
    kinetic, _ = plot.invariants(T, states, moments, ax=_ax()).get_lines()
    K = energy - potential
    np.testing.assert_allclose(kinetic.get_ydata()[1:], (np.abs(K - K[0]) / K[0])[1:], rtol=1e-9)
    assert kinetic.get_label() == "kinetic energy" and kinetic.get_ydata()[-1] > 1e-2
    pushed = spinax.RigidBody(moments, spinax.BodyTorque(np.ones(3)))  # no potential
    pushed_line, _ = plot.invariants(T, states, pushed, ax=_ax()).get_lines()
    assert pushed_line.get_label() == "kinetic energy"
    np.testing.assert_array_equal(pushed_line.get_ydata(), kinetic.get_ydata())


def test_triads_mark_events_between_the_triads():
    q = np.broadcast_to([1.0, 0, 0, 0], (3, 4))
    ax = plot.triads(q, times=[0.0, 2.0, 4.0], ax=_ax(), spacing=2.5, events={3.0: "flip"})
    (line,) = ax.get_lines()
    np.testing.assert_allclose(line.get_xdata(), [3.75, 3.75])  # halfway between triads 1, 2
    assert "flip (t = 3)" in [t.get_text() for t in ax.texts]
    assert line.get_ydata()[1] < ax.get_ylim()[1]
    with pytest.raises(ValueError, match="times"):
        plot.triads(q, ax=_ax(), events={3.0: "flip"})


def test_polhode_keeps_every_body_visible():
    """A body at rest about a stable axis has a loop smaller than the line: it is drawn after
    the larger curves, over them, with its own style and a marker at its start."""
    big = np.stack([np.cos(T), np.sin(T), np.full_like(T, 0.2)], axis=-1)
    tiny = np.broadcast_to([0.0, 0.0, 1.0], (11, 3))  # a point at the z pole
    omega = np.stack([tiny, big, big * [1, 1, -1]], axis=1)
    states = spinax.State(np.broadcast_to([1.0, 0, 0, 0], (11, 3, 4)), omega)
    ax = plot.polhode(states, spinax.PrincipalMoments(np.array([1.0, 2.0, 3.0])), ax=_ax("3d"))
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert ax.computed_zorder is False
    assert lines["body 0"].get_zorder() > max(lines[k].get_zorder() for k in ("body 1", "body 2"))
    assert len({(x.get_linestyle(), x.get_marker(), x.get_color()) for x in lines.values()}) == 3
    assert lines["body 0"].get_marker() != "None" and lines["body 0"].get_markevery() == [0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["body 0", "body 1", "body 2"]
