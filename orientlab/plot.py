"""Pictures of orientations: coordinate frames drawn as three coloured, labelled axes.

matplotlib is imported when a function is first called, never by ``import orientlab``.
Every function takes ``ax=None`` (a new 3D axis is created) and returns the axis.

Glossary: ``R`` a rotation matrix (its columns are the frame's axes in the world),
``origin`` a 3-vector, ``ax`` a matplotlib 3D axis.
"""

from __future__ import annotations

import numpy as np

from ._arrays import as_matrix, as_vector

__all__ = ["draw_frame", "draw_frames", "draw_point", "draw_rotation_axis", "new_axes", "rpy_explorer"]

AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")


def new_axes(ax=None, limit: float = 1.2, title: str | None = None, ned: bool = False):
    """A 3D axis with equal scales and labelled x, y, z (created if ``ax`` is None).

    ``ned=True`` draws North-East-Down the way it is meant: z pointing down (the y and z axes of
    the view are both flipped, a half turn about x, so the picture stays right-handed).
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(4.2, 4.2))
        ax = fig.add_subplot(projection="3d")
    ax.set_xlim(-limit, limit)
    ax.set_ylim(-limit, limit)
    ax.set_zlim(-limit, limit)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    if ned:
        ax.invert_yaxis()
        ax.invert_zaxis()
        ax.set_xlabel("x (north)")
        ax.set_ylabel("y (east)")
        ax.set_zlabel("z (down)")
    if title:
        ax.set_title(title)
    return ax


def draw_frame(R=None, ax=None, origin=(0.0, 0.0, 0.0), label: str = "", scale: float = 1.0,
               alpha: float = 1.0, linestyle: str = "-"):
    """Draw the frame whose axes are the columns of ``R``: x red, y green, z blue.

    Parameters
    ----------
    R : array_like, shape (3, 3), optional
        Orientation of the frame in the plot's (world) frame; the identity if None.
    ax : matplotlib 3D axis, optional
    origin : array_like, shape (3,)
    label : str
        Frame name, e.g. ``"c"``; axes are labelled ``x_c``, ``y_c``, ``z_c``.
    scale, alpha, linestyle
        Arrow length and style.

    Returns
    -------
    ax
    """
    R = np.eye(3) if R is None else as_matrix(R, "R")
    if R.shape != (3, 3):
        raise ValueError(f"draw_frame draws one frame: expected R of shape (3, 3), got {R.shape}")
    o = as_vector(origin, "origin")
    ax = new_axes(ax) if ax is None else ax
    for i, (name, color) in enumerate(zip("xyz", AXIS_COLORS, strict=True)):
        d = scale * R[:, i]
        ax.quiver(*o, *d, color=color, alpha=alpha, linestyle=linestyle, arrow_length_ratio=0.12)
        text = f"${name}_{{{label}}}$" if label else f"${name}$"
        ax.text(*(o + 1.1 * d), text, color=color)
    return ax


def draw_frames(Rs, labels=None, overlay: bool = False, titles=None):
    """Several frames, side by side (one axis each) or overlaid on one axis.

    Parameters
    ----------
    Rs : sequence of array_like, shape (3, 3)
    labels : sequence of str, optional
    overlay : bool
        Draw all on one axis, the first solid and the others dashed.
    titles : sequence of str, optional
        Panel titles (side by side only).

    Returns
    -------
    list of axes (one element when ``overlay``)
    """
    import matplotlib.pyplot as plt

    Rs = list(Rs)
    labels = list(labels) if labels is not None else [""] * len(Rs)
    if overlay:
        ax = new_axes()
        for k, (R, lab) in enumerate(zip(Rs, labels, strict=True)):
            draw_frame(R, ax, label=lab, linestyle="-" if k == 0 else "--", alpha=1 if k == 0 else 0.8)
        return [ax]
    fig = plt.figure(figsize=(3.6 * len(Rs), 3.6))
    axes = []
    for k, (R, lab) in enumerate(zip(Rs, labels, strict=True)):
        ax = fig.add_subplot(1, len(Rs), k + 1, projection="3d")
        new_axes(ax, title=titles[k] if titles else None)
        draw_frame(np.eye(3), ax, alpha=0.25)
        draw_frame(R, ax, label=lab)
        axes.append(ax)
    return axes


def draw_point(x, ax=None, label: str = "", color: str = "black", image=None):
    """A point (and optionally its image under a rotation, joined by a dotted arc).

    Parameters
    ----------
    x : array_like, shape (3,)
    image : array_like, shape (3,), optional
        Where the point goes, e.g. ``R @ x``.
    """
    x = as_vector(x, "x")
    ax = new_axes(ax) if ax is None else ax
    ax.scatter(*x, color=color, s=30)
    if label:
        ax.text(*(x * 0.8 + np.array([0.0, 0.0, 0.25])), label, color=color)
    if image is not None:
        y = as_vector(image, "image")
        ax.scatter(*y, color=color, marker="^", s=40)
        # the arc between them, drawn on the sphere through both
        t = np.linspace(0.0, 1.0, 30)[:, None]
        path = (1 - t) * x + t * y
        r = (1 - t) * np.linalg.norm(x) + t * np.linalg.norm(y)
        n = np.linalg.norm(path, axis=1, keepdims=True)
        path = np.where(n > 1e-12, path / np.where(n > 1e-12, n, 1) * r, path)
        ax.plot(*path.T, ":", color=color)
        if label:
            ax.text(*(y * 0.8 + np.array([0.0, 0.0, 0.25])), label + "'", color=color)
    return ax


def draw_rotation_axis(R, ax=None, label: str = ""):
    """A rotation drawn as its axis (black) with the world frame and the rotated frame."""
    from .axis_angle import axis_angle_from_matrix

    axis, angle = axis_angle_from_matrix(R)
    ax = new_axes(ax, title=f"angle = {np.degrees(angle):.1f} deg")
    draw_frame(np.eye(3), ax, alpha=0.3)
    draw_frame(R, ax, label=label)
    ax.plot(*np.stack([-1.3 * axis, 1.3 * axis]).T, color="black", linewidth=2)
    ax.text(*(1.35 * axis), "v", color="black")
    return ax


def rpy_explorer(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0, ned: bool = True):
    """Sliders for roll, pitch and yaw (degrees) that redraw the body frame.

    Drawn in North-East-Down by default (z down, as the lecture's navigation frame), so a positive
    pitch shows the nose (x_b) going up.

    Needs ipywidgets in a live notebook; without it (or when executed headless, as in
    CI) draws the frame once for the given angles and returns None.
    """
    from .euler import matrix_from_rpy

    def show(roll=roll, pitch=pitch, yaw=yaw):
        import matplotlib.pyplot as plt

        R = matrix_from_rpy(roll, pitch, yaw, degrees=True)
        ax = new_axes(title=f"roll {roll:.0f}, pitch {pitch:.0f}, yaw {yaw:.0f} deg", ned=ned)
        draw_frame(np.eye(3), ax, label="w", alpha=0.3)
        draw_frame(R, ax, label="b")
        plt.show()

    try:
        import ipywidgets as widgets
        from IPython import get_ipython

        kernel = get_ipython()
        if kernel is None or not hasattr(kernel, "kernel"):
            raise ImportError("no live kernel")
    except ImportError:
        show()
        return None
    sliders = {name: widgets.FloatSlider(value=v, min=-180, max=180, step=1, description=name)
               for name, v in (("roll", roll), ("pitch", pitch), ("yaw", yaw))}
    sliders["pitch"].min, sliders["pitch"].max = -90, 90
    widgets.interact(show, **sliders)
    return None
