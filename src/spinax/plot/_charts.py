"""The charts of ``spinax.plot``: time series, triads, polhode, log-log comparisons."""

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import analysis, quaternion
from ..models import AbstractInertia, RigidBody, State
from ._backend import axes

_AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")
_TINY = 1e-17  # floor for log axes: an exactly conserved invariant still shows up
_LINE_STYLES = ("-", "--", "-.", ":")
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def omega(
    t,
    omega,
    *,
    reference=None,
    ax: Any = None,
    title: str | None = None,
) -> Any:
    """Body-frame angular velocity components ω_x, ω_y, ω_z (rad/s) against time.

    Args:
        t: times ``(T,)``.
        omega: ``ω^B`` of one body, ``(T, 3)``.
        reference: another ``(T, 3)`` run (e.g. ``spinax.exact.free_motion``), drawn dashed.
        ax: axes to draw on (default: a new figure).
        title: axes title.
    """
    ax = axes(ax)
    t, omega = np.asarray(t), np.asarray(omega)
    for k, (name, colour) in enumerate(zip("xyz", _AXIS_COLOURS, strict=True)):
        ax.plot(t, omega[:, k], color=colour, label=f"$\\omega_{name}$")
        if reference is not None:
            ax.plot(t, np.asarray(reference)[:, k], color="k", lw=0.8, ls="--")
    if reference is not None:
        ax.plot([], [], color="k", lw=0.8, ls="--", label="reference")
    ax.set(xlabel="t (s)", ylabel="$\\omega^B$ (rad/s)", title=title)
    ax.legend(loc="best", fontsize="small")
    return ax


def invariants(
    t, states: State, inertia: AbstractInertia | RigidBody, *, ax: Any = None, label: str = ""
) -> Any:
    """Relative drift of the energy and of |L| from their initial values, over time.

    With a ``RigidBody`` the energy is the total one, kinetic plus the torque law's potential
    (``spinax.analysis.total_energy``: conserved under ``Gravity`` as well as torque-free);
    with an inertia model alone, or a law without a potential (``analysis.has_potential``),
    the kinetic energy (labelled so). The drift is ``|E(t) − E(0)| / (K(0) +
    |V(0)|)`` (``K`` kinetic, ``V`` potential: a positive scale even where ``E(0) = 0``) and
    ``||L(t)| − |L(0)|| / |L(0)|``; for a batch the worst body at each time. Both are conserved
    by torque-free motion, so this is the integrator's error there (|L| is not conserved under
    gravity).

    Args:
        t: times ``(T,)``.
        states: ``State`` with ``q (T, *batch, 4)``, ``ω (T, *batch, 3)``.
        inertia: the bodies' ``RigidBody`` (total energy) or inertia model (kinetic energy).
        ax: axes (default: a new figure); the y axis is logarithmic.
        label: prefix for the legend entries (to compare runs on one axes).
    """
    ax = axes(ax)
    kinetic = np.asarray(analysis.kinetic_energy(states, inertia))
    if isinstance(inertia, RigidBody) and analysis.has_potential(inertia.torque):
        potential = np.asarray(analysis.potential_energy(states, inertia))
        energy, name = kinetic + potential, "energy"
        scale = np.abs(kinetic[:1]) + np.abs(potential[:1])
    else:
        energy, name, scale = kinetic, "kinetic energy", np.abs(kinetic[:1])
    momentum = np.asarray(analysis.angular_momentum_norm(states, inertia))
    colour = None  # one colour per run: energy solid, |L| dashed
    for what, series, norm, style in (
        (name, energy, scale, "-"),
        ("|L|", momentum, np.abs(momentum[:1]), "--"),
    ):
        drift = np.abs(series - series[:1]) / norm
        worst = drift.reshape(drift.shape[0], -1).max(axis=-1)
        (line,) = ax.semilogy(
            np.asarray(t), np.maximum(worst, _TINY), ls=style, color=colour, label=f"{label}{what}"
        )
        colour = line.get_color()
    ax.set(xlabel="t (s)", ylabel="relative drift")
    ax.legend(loc="best", fontsize="small")
    return ax


def _view(elev: float, azim: float) -> np.ndarray:
    """``(2, 3)``: the screen right and up directions of a camera at elevation ``elev`` and
    azimuth ``azim`` (degrees, matplotlib's ``view_init`` convention), orthographic."""
    e, a = np.deg2rad(elev), np.deg2rad(azim)
    right = [-np.sin(a), np.cos(a), 0.0]
    up = [-np.sin(e) * np.cos(a), -np.sin(e) * np.sin(a), np.cos(e)]
    return np.array([right, up])


def triads(
    q,
    *,
    times=None,
    ax: Any = None,
    spacing: float = 2.5,
    elev: float = 20.0,
    azim: float = -80.0,
    events: Mapping[float, str] | None = None,
) -> Any:
    """The body axes ``e_x, e_y, e_z`` (red, green, blue; the columns of ``R^GB``), in a row.

    Each triad is drawn in an orthographic view of the global frame (``elev``, ``azim`` as in
    matplotlib's ``view_init``) on ordinary 2D axes, so a row of triads fills a wide figure
    and none is clipped; the axis pointing away from the viewer is drawn first.

    Args:
        q: orientations ``q^GB`` of one body at K chosen times, ``(K, 4)``.
        times: the K times, increasing, written under each triad.
        ax: 2D axes (default: a new figure).
        spacing: distance between consecutive triads, in units of an axis' length.
        elev, azim: the viewing direction, degrees.
        events: ``{time: label}``, e.g. ``{6.1: "flip"}``: each drawn as a dashed line
            between the triads, where its time falls between theirs (linearly), labelled
            above the row; needs ``times``.
    """
    ax = axes(ax, figsize=(7.0, 2.0))
    R = np.asarray(quaternion.to_matrix(np.asarray(q)))
    view = _view(elev, azim)
    towards_viewer = np.cross(view[0], view[1])
    for k, frame in enumerate(R):
        x0 = k * spacing
        for j in np.argsort(towards_viewer @ frame):
            dx, dy = view @ frame[:, j]
            ax.arrow(
                x0,
                0.0,
                dx,
                dy,
                color=_AXIS_COLOURS[j],
                width=0.03,
                head_width=0.14,
                length_includes_head=True,
            )
        if times is not None:
            ax.text(x0, -1.3, f"t = {float(np.asarray(times)[k]):.3g}", ha="center", va="top")
    top = 1.2
    if events:
        if times is None:
            raise ValueError("triads: events need the triads' times")
        top = 1.75
        positions = spacing * np.arange(len(R))
        for when, text in events.items():
            x = float(np.interp(when, np.asarray(times, dtype=float), positions))
            ax.plot([x, x], [-1.2, 1.25], color="0.35", lw=1.0, ls="--")
            ax.text(x, 1.3, f"{text} (t = {when:.3g})", ha="center", va="bottom", color="0.2")
    ax.set(xlim=(-1.2, (len(R) - 1) * spacing + 1.2), ylim=(-1.75, top), aspect="equal")
    ax.set_axis_off()
    return ax


def polhode(
    states: State,
    inertia: AbstractInertia | RigidBody,
    *,
    ax: Any = None,
    labels: Sequence[str] | None = None,
) -> Any:
    """The path of ``L^B / |L|`` on the body-frame unit sphere (the polhode family).

    Torque-free motion keeps ``L^B`` on the intersection of the momentum sphere and the energy
    ellipsoid: closed loops around the major and minor axes, the separatrix through the
    intermediate axis. Each body has its own colour, line style and a marker at its start
    (``t = 0``); the smallest curves are drawn last, so a body spinning close to a stable axis
    (a loop smaller than the line width) still shows as its marker.

    Args:
        states: ``State`` with ``ω (T, 3)`` or ``(T, N, 3)`` (one curve per body).
        inertia: the bodies' inertia model or ``RigidBody``.
        ax: 3D axes (default: a new figure).
        labels: one legend entry per body (default ``body 0``, ``body 1``, ...; no legend
            for a single body).
    """
    ax = axes(ax, projection="3d", figsize=(5.0, 5.0))
    L = np.asarray(analysis.angular_momentum(states, inertia))
    L = L / np.linalg.norm(L, axis=-1, keepdims=True)
    curves = L.reshape(L.shape[0], -1, 3)
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.linspace(0, np.pi, 15))
    sphere = (np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v))
    ax.plot_wireframe(*sphere, lw=0.2, color="0.7", zorder=1)
    if labels is None:
        labels = [f"body {n}" for n in range(curves.shape[1])]
    labels = list(labels)
    if len(labels) != curves.shape[1]:
        raise ValueError(f"polhode: {curves.shape[1]} bodies but {len(labels)} labels")
    # A body spinning near a stable axis has a loop too small to see, and another body's curve
    # may pass over it: draw in our order (not by depth), the smallest curves last, each with
    # its own line style and a marker at its start, so every body stays visible.
    ax.computed_zorder = False
    extent = np.ptp(curves, axis=0).max(axis=-1)
    for rank, n in enumerate(np.argsort(-extent, kind="stable")):
        ax.plot(
            *curves[:, n].T,
            lw=1.2,
            ls=_LINE_STYLES[n % len(_LINE_STYLES)],
            marker=_MARKERS[n % len(_MARKERS)],
            markevery=[0],
            ms=6,
            color=f"C{n}",
            label=labels[n],
            zorder=2 + rank,
        )
    if curves.shape[1] > 1:
        handles, names = ax.get_legend_handles_labels()
        order = np.argsort([labels.index(name) for name in names], kind="stable")
        ax.legend(
            [handles[i] for i in order],
            [names[i] for i in order],
            loc="upper left",
            fontsize="small",
        )
    unit = [-1, 0, 1]  # on a unit sphere three ticks per axis suffice, and do not collide
    ax.set(xlabel=r"$L_x/|L|$", ylabel=r"$L_y/|L|$", zlabel=r"$L_z/|L|$")
    ax.set(xticks=unit, yticks=unit, zticks=unit)
    ax.set_box_aspect((1, 1, 1))
    return ax


def _loglog(curves: Mapping[str, Sequence], ax: Any, xlabel: str, ylabel: str, title) -> Any:
    ax = axes(ax)
    from matplotlib import ticker  # installed: axes() has made the axes

    for name, (x, y) in curves.items():
        ax.loglog(np.asarray(x), np.asarray(y), marker="o", ms=3, label=name)
    for axis in (ax.xaxis, ax.yaxis):
        # Within a decade, label 2× and 5× only: all eight minor labels would overlap.
        axis.set_minor_locator(ticker.LogLocator(subs=(2.0, 5.0)))
        axis.set_minor_formatter(ticker.LogFormatterSciNotation(minor_thresholds=(1, 1)))
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax


def work_precision(
    curves: Mapping[str, Sequence],
    *,
    ax: Any = None,
    xlabel: str = "error",
    ylabel: str = "wall time per body-step (s)",
    title: str | None = None,
) -> Any:
    """Work-precision chart: one log-log curve ``(error, cost)`` per solver.

    Args:
        curves: ``{solver name: (errors, costs)}``, arrays of equal length (one point per
            tolerance or step size).
        ax, xlabel, ylabel, title: the axes and their labels.
    """
    return _loglog(curves, ax, xlabel, ylabel, title)


def stability(
    curves: Mapping[str, Sequence],
    *,
    ax: Any = None,
    xlabel: str = "step size dt (s)",
    ylabel: str = "relative energy drift",
    title: str | None = None,
) -> Any:
    """Stability chart: one log-log curve ``(dt, drift)`` per solver (long-run invariant drift
    against the step size; where a curve shoots up, the scheme has gone unstable).

    Args:
        curves: ``{solver name: (step sizes, drifts)}``.
        ax, xlabel, ylabel, title: the axes and their labels.
    """
    return _loglog(curves, ax, xlabel, ylabel, title)
