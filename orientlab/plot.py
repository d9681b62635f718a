"""Pictures of orientations: coordinate frames drawn as three coloured, labelled axes.

matplotlib is imported when a function is first called, never by ``import orientlab``.
Every function takes ``ax=None`` (a new 3D axis is created) and returns the axis.

Glossary: ``R`` a rotation matrix (its columns are the frame's axes in the world),
``origin`` a 3-vector, ``ax`` a matplotlib 3D axis.
"""

from __future__ import annotations

import numpy as np

from ._arrays import as_matrix, as_vector

__all__ = ["alt_text", "draw_frame", "draw_frames", "draw_point", "draw_rotation_axis", "new_axes",
           "rpy_explorer"]

AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")
# Where a label may sit along its arrow (times the arrow's length), tried in this order until it
# overlaps no label already on the axis; two frames that coincide then keep readable labels.
LABEL_STEPS = (1.12, 1.32, 0.78, 1.52, 0.58)
LABEL_GAP_PX = 2.0


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:.2f}" for x in np.asarray(v, dtype=float) + 0.0) + ")"


def _describe(ax, text: str):
    """Add a sentence to the axis's description, read by :func:`alt_text`."""
    ax.__dict__.setdefault("_orientlab_alt", []).append(text)


def _label_box(ax, point, text: str, fontsize: float):
    """The label's box in display pixels (x0, y0, x1, y1), centred on the projected ``point``."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextToPath
    from mpl_toolkits.mplot3d import proj3d

    x, y, _ = proj3d.proj_transform(*point, ax.get_proj())
    cx, cy = ax.transData.transform((x, y))
    w, h, _ = TextToPath().get_text_width_height_descent(text, FontProperties(size=fontsize),
                                                         ismath="$" in text)
    w, h = (w * ax.figure.dpi / 72 / 2 + LABEL_GAP_PX, h * ax.figure.dpi / 72 / 2 + LABEL_GAP_PX)
    return (cx - w, cy - h, cx + w, cy + h)


def _place_label(ax, anchor, direction, text: str, color: str):
    """Write ``text`` at ``anchor + s * direction`` for the first step s in LABEL_STEPS whose box
    overlaps no label already placed on ``ax`` (the first step if every one does)."""
    import matplotlib

    fontsize = matplotlib.rcParams["font.size"]
    placed = ax.__dict__.setdefault("_orientlab_boxes", [])
    anchor, direction = np.asarray(anchor, float), np.asarray(direction, float)
    choice = None
    for step in LABEL_STEPS:
        box = _label_box(ax, anchor + step * direction, text, fontsize)
        if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in placed):
            choice = (step, box)
            break
    step, box = choice or (LABEL_STEPS[0], _label_box(ax, anchor + LABEL_STEPS[0] * direction, text,
                                                       fontsize))
    placed.append(box)
    return ax.text(*(anchor + step * direction), text, color=color, ha="center", va="center",
                   fontsize=fontsize)


def alt_text(fig) -> str:
    """A description of ``fig`` in words, for a screen reader (the figure's alt text).

    Frames, points and rotation axes drawn by this module describe themselves with their numbers
    ("frame b: x_b points to (0.87, 0.50, 0.00), ..."); any other plot is described by its titles,
    axis labels and legend.
    """
    panels = []
    axes = fig.get_axes()
    for k, ax in enumerate(axes):
        words = [f"panel {k + 1} of {len(axes)}" if len(axes) > 1 else "picture"]
        if ax.get_title():
            words[0] += f" '{ax.get_title()}'"
        parts = list(ax.__dict__.get("_orientlab_alt", []))
        if not parts:
            labels = [lab for lab in (ax.get_xlabel(), ax.get_ylabel()) if lab]
            if labels:
                parts.append("plot of " + " against ".join(reversed(labels)))
            lines = [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]
            if lines:
                parts.append("lines: " + ", ".join(lines))
        panels.append(words[0] + (": " + "; ".join(parts) if parts else ""))
    text = ". ".join(panels) + "." if panels else "An empty figure."
    return text.replace("$", "").replace("\\", "")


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
        _describe(ax, "axes north, east, down (z drawn pointing down)")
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
        _place_label(ax, o, d, f"${name}_{{{label}}}$" if label else f"${name}$", color)
    names = [f"{n}_{label}" if label else n for n in "xyz"]
    where = f" at {_vec(o)}" if np.any(o) else ""
    _describe(ax, (f"frame {label}" if label else "a frame") + where + ": " + ", ".join(
        f"{n} points to {_vec(R[:, i])}" for i, n in enumerate(names)))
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
    up = np.array([0.0, 0.0, 0.2])
    if label:
        _place_label(ax, x, up, label, color)
    _describe(ax, f"point {label} at {_vec(x)}" if label else f"a point at {_vec(x)}")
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
            _place_label(ax, y, up, label + "'", color)
        _describe(ax, f"moved to {_vec(y)} (dotted arc)")
    return ax


def draw_rotation_axis(R, ax=None, label: str = ""):
    """A rotation drawn as its axis (black) with the world frame and the rotated frame."""
    from .axis_angle import axis_angle_from_matrix

    axis, angle = axis_angle_from_matrix(R)
    ax = new_axes(ax, title=f"angle = {np.degrees(angle):.1f} deg")
    draw_frame(np.eye(3), ax, alpha=0.3)
    draw_frame(R, ax, label=label)
    ax.plot(*np.stack([-1.3 * axis, 1.3 * axis]).T, color="black", linewidth=2)
    _place_label(ax, np.zeros(3), 1.3 * axis, "v", "black")
    _describe(ax, f"rotation axis v = {_vec(axis)} (black line), angle {np.degrees(angle):.1f} deg")
    return ax


def figure_bundle(fig) -> dict:
    """``fig`` as a display bundle: the PNG, an ``<img>`` with :func:`alt_text` (JupyterLab shows
    this one; a screen reader reads its alt text) and the alt text as plain text."""
    import base64
    import html
    import io

    buf = io.BytesIO()
    fig.canvas.print_figure(buf, format="png", bbox_inches="tight", facecolor="white")
    png = base64.b64encode(buf.getvalue()).decode("ascii")
    alt = alt_text(fig)
    return {"image/png": png, "text/plain": alt,
            "text/html": f'<img src="data:image/png;base64,{png}" alt="{html.escape(alt)}">'}


def _live_kernel() -> bool:
    try:
        import ipywidgets  # noqa: F401
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")


def rpy_explorer(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0, ned: bool = True):
    """Sliders for roll, pitch and yaw (degrees) that redraw the body frame.

    Drawn in North-East-Down by default (z down, as the lecture's navigation frame), so a positive
    pitch shows the nose (x_b) going up.

    The picture is an ordinary image output that the sliders update in place, so a saved notebook,
    or one executed headless (nbclient, nbval), keeps the last picture. Outside a kernel (a script)
    the frame is drawn once for the given angles. Returns None.
    """
    import matplotlib.pyplot as plt

    from .euler import matrix_from_rpy

    def draw(roll, pitch, yaw):
        R = matrix_from_rpy(roll, pitch, yaw, degrees=True)
        ax = new_axes(title=f"roll {roll:.0f}, pitch {pitch:.0f}, yaw {yaw:.0f} deg", ned=ned)
        draw_frame(np.eye(3), ax, label="w", alpha=0.3)
        draw_frame(R, ax, label="b")
        return ax.figure

    if not _live_kernel():
        draw(roll, pitch, yaw)
        plt.show()
        return None
    import ipywidgets as widgets
    from IPython.display import display

    def picture(**angles):
        fig = draw(**angles)
        try:
            return figure_bundle(fig)
        finally:
            plt.close(fig)

    sliders = {name: widgets.FloatSlider(value=v, min=-90 if name == "pitch" else -180,
                                         max=90 if name == "pitch" else 180, step=1,
                                         description=name, continuous_update=False)
               for name, v in (("roll", roll), ("pitch", pitch), ("yaw", yaw))}
    display(widgets.HBox(list(sliders.values())))
    handle = display(picture(roll=roll, pitch=pitch, yaw=yaw), raw=True, display_id=True)

    def redraw(_change):
        handle.update(picture(**{name: s.value for name, s in sliders.items()}), raw=True)

    for slider in sliders.values():
        slider.observe(redraw, names="value")
    return None
