"""Pictures of orientations: coordinate frames drawn as three coloured, labelled axes.

matplotlib is imported when a function is first called, never by ``import orientlab``.
Every drawing function takes ``ax=None`` (a new 3D axis is created) and returns the axis.

Every 3D picture is seen from a view chosen for what it shows: the view nearest matplotlib's
default (elevation 30°, azimuth -60°) from which every arrow shows at least
:data:`MIN_FORESHORTENING` of its length and any two arrows from one point are at least
:data:`MIN_SEPARATION_DEG` apart on the screen (two arrows that point the same way in space are
told apart by their lengths instead: a reference frame is drawn longer and faint). The labels are
then placed where they cover no other label and no point.

Glossary: ``R`` a rotation matrix (its columns are the frame's axes in the world),
``origin`` a 3-vector, ``axis`` a rotation axis, ``angle`` in radians, ``ax`` a matplotlib 3D axis.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from ._arrays import as_matrix, as_vector

__all__ = ["alt_text", "draw_frame", "draw_frames", "draw_point", "draw_rodrigues", "draw_rotation_axis",
           "figure_bundle", "new_axes", "rodrigues_parts", "rpy_explorer", "rpy_picture", "turnable"]

AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")
# Where a label may sit along its arrow (times the arrow's length), tried in this order until it
# overlaps no label or point already on the axis; two frames that coincide then keep readable labels.
LABEL_STEPS = (1.12, 1.32, 0.78, 1.52, 0.58)
LABEL_GAP_PX = 2.0
#: A reference frame (the world, frame a) is drawn this much longer than the frame it is compared
#: with, and faint: where an axis of the frame lies on a reference axis, the reference's head shows.
REFERENCE_SCALE = 1.25
REFERENCE_ALPHA = 0.35
#: The view a picture starts from (matplotlib's default), and the targets of the view it is given.
PREFERRED_VIEW = (30.0, -60.0)
MIN_FORESHORTENING = 0.4      # screen length / the longest the arrow can look from any view
MIN_SEPARATION_DEG = 15.0     # between the screen directions of two arrows from one point
MIN_GAP_PX = 8.0              # between two nearly parallel arrows that start at different points
SAME_DIRECTION_DEG = 1.0      # arrows closer than this in space lie on one line (told apart by length)
MIN_ARC_OPENING = 0.4         # an arc of the angle, seen obliquely: its narrowest over its widest extent
MARKER_SIZE = 30              # points^2, as matplotlib's scatter


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:.2f}" for x in np.asarray(v, dtype=float) + 0.0) + ")"


def _describe(ax, text: str):
    """Add a sentence to the axis's description, read by :func:`alt_text`."""
    ax.__dict__.setdefault("_orientlab_alt", []).append(text)


def _records(ax, kind: str) -> list:
    """What this module drew on ``ax``: ``arrows`` (start, vector), ``arcs`` (the two unit vectors
    of their plane), ``labels`` (text, anchor, direction, steps) and ``points`` (position), used to
    choose the view and place the labels."""
    return ax.__dict__.setdefault(f"_orientlab_{kind}", [])


# --------------------------------------------------------------------------------------------
# Screen geometry: matplotlib's own projection (Axes3D.get_proj, proj3d.proj_transform)


def _screen(ax, points, M=None) -> np.ndarray:
    """Display pixels (n, 2) of 3D ``points`` (n, 3) under the view ``M`` (default: ax's current)."""
    from mpl_toolkits.mplot3d import proj3d

    p = np.asarray(points, dtype=float).reshape(-1, 3)
    x, y, _ = proj3d.proj_transform(p[:, 0], p[:, 1], p[:, 2], ax.get_proj() if M is None else M)
    return ax.transData.transform(np.column_stack([x, y]))


def _angle_deg(a, b) -> float:
    """Angle between two vectors (any dimension), degrees, in [0, 180]."""
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0:
        return 0.0
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b) / (na * nb), -1.0, 1.0))))


def _segment_gap(p, d, q, e) -> float:
    """Smallest distance between the 2D segments p..p+d and q..q+e (0 if they cross)."""
    def point_to_segment(x, a, u):
        t = np.clip(np.dot(x - a, u) / max(np.dot(u, u), 1e-12), 0.0, 1.0)
        return float(np.linalg.norm(x - (a + t * u)))

    cross = lambda u, w: u[0] * w[1] - u[1] * w[0]  # noqa: E731
    denom = cross(d, e)
    if abs(denom) > 1e-12:
        s, t = cross(q - p, e) / denom, cross(q - p, d) / denom
        if 0 <= s <= 1 and 0 <= t <= 1:
            return 0.0
    return min(point_to_segment(p, q, e), point_to_segment(p + d, q, e),
               point_to_segment(q, p, d), point_to_segment(q + e, p, d))


def _view_margin(ax, M) -> float:
    """How well the view ``M`` shows the arrows on ``ax``: the smallest of (foreshortening /
    MIN_FORESHORTENING), (screen angle / its target) over arrows and pairs, and (opening /
    MIN_ARC_OPENING) over the arcs of angles; >= 1 is good."""
    arrows = _records(ax, "arrows")
    if not arrows:
        return np.inf
    starts = np.array([a[0] for a in arrows])
    vecs = np.array([a[1] for a in arrows])
    p0 = _screen(ax, starts, M)
    d = _screen(ax, starts + vecs, M) - p0
    jac = (_screen(ax, 1e-3 * np.eye(3), M) - _screen(ax, np.zeros(3), M)) / 1e-3
    widest = np.linalg.svd(jac, compute_uv=False)[0]
    margin = float(np.min(np.linalg.norm(d, axis=1) / (np.linalg.norm(vecs, axis=1) * widest)))
    margin /= MIN_FORESHORTENING
    for u, w in _records(ax, "arcs"):
        s = np.linalg.svd(np.column_stack([jac.T @ u, jac.T @ w]), compute_uv=False)
        margin = min(margin, s[1] / s[0] / MIN_ARC_OPENING)
    for i, j in combinations(range(len(arrows)), 2):
        apart = _angle_deg(vecs[i], vecs[j])
        if apart < SAME_DIRECTION_DEG:
            continue
        on_screen = _angle_deg(d[i], d[j])
        if np.allclose(starts[i], starts[j]):
            margin = min(margin, on_screen / min(MIN_SEPARATION_DEG, apart / 2))
        elif on_screen < MIN_SEPARATION_DEG:
            margin = min(margin, _segment_gap(p0[i], d[i], p0[j], d[j]) / MIN_GAP_PX)
    return margin


def _views():
    """Candidate views (elevation, azimuth), nearest :data:`PREFERRED_VIEW` first."""
    e0, a0 = PREFERRED_VIEW
    grid = [(float(e), float(a)) for e in range(10, 55, 5) for a in range(-180, 180, 10)]
    return sorted(grid, key=lambda v: abs(v[0] - e0) + abs((v[1] - a0 + 180) % 360 - 180))


def _choose_view(ax) -> None:
    """Turn ``ax`` to the first view of :func:`_views` whose margin is >= 1 (else the best one)."""
    best = None
    for elev, azim in _views():
        ax.view_init(elev=elev, azim=azim)
        margin = _view_margin(ax, ax.get_proj())
        if margin >= 1.0:
            return
        if best is None or margin > best[0]:
            best = (margin, elev, azim)
    ax.view_init(elev=best[1], azim=best[2])


# --------------------------------------------------------------------------------------------
# Labels


def _label_box(ax, point, text: str, fontsize: float, M=None):
    """The label's box in display pixels (x0, y0, x1, y1), centred on the projected ``point``."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import text_to_path  # one parser: its cache keeps each label's layout

    cx, cy = _screen(ax, point, M)[0]
    w, h, _ = text_to_path.get_text_width_height_descent(text, FontProperties(size=fontsize),
                                                         ismath="$" in text)
    w, h = (w * ax.figure.dpi / 72 / 2 + LABEL_GAP_PX, h * ax.figure.dpi / 72 / 2 + LABEL_GAP_PX)
    return (cx - w, cy - h, cx + w, cy + h)


def _marker_box(ax, point, M=None):
    """The box a point marker of :data:`MARKER_SIZE` covers, in display pixels."""
    cx, cy = _screen(ax, point, M)[0]
    r = np.sqrt(MARKER_SIZE) / 2 * ax.figure.dpi / 72 + LABEL_GAP_PX
    return (cx - r, cy - r, cx + r, cy + r)


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _add_label(ax, anchor, direction, text: str, color: str, steps=LABEL_STEPS):
    """A label for an arrow from ``anchor`` along ``direction``; placed by :func:`_place_labels`."""
    import matplotlib

    anchor, direction = np.asarray(anchor, float), np.asarray(direction, float)
    artist = ax.text(*(anchor + steps[0] * direction), text, color=color, ha="center", va="center",
                     fontsize=matplotlib.rcParams["font.size"])
    _records(ax, "labels").append((artist, anchor, direction, tuple(steps)))
    return artist


def _place_labels(ax) -> None:
    """Move each label to the first of its steps whose box overlaps no label placed before it and
    no point marker (the first step if every one does), under the current view."""
    M = ax.get_proj()
    taken = [_marker_box(ax, p, M) for p in _records(ax, "points") + _records(ax, "keep_clear")]
    for artist, anchor, direction, steps in _records(ax, "labels"):
        text, size = artist.get_text(), artist.get_fontsize()
        boxes = [(s, _label_box(ax, anchor + s * direction, text, size, M)) for s in steps]
        step, box = next(((s, b) for s, b in boxes if not any(_overlap(b, t) for t in taken)), boxes[0])
        artist.set_position_3d(anchor + step * direction)
        taken.append(box)


def _layout(ax) -> None:
    """Choose the view for what is on ``ax``, then place its labels for that view."""
    _choose_view(ax)
    _place_labels(ax)


def _arrow(ax, start, vector, color, label="", steps=LABEL_STEPS, **style):
    """One arrow (matplotlib's quiver) from ``start`` along ``vector``, recorded for the layout."""
    start, vector = np.asarray(start, float), np.asarray(vector, float)
    style.setdefault("arrow_length_ratio", 0.12)
    ax.quiver(*start, *vector, color=color, **style)
    _records(ax, "arrows").append((start, vector))
    if label:
        _add_label(ax, start, vector, label, color, steps)


# --------------------------------------------------------------------------------------------
# Description


def alt_text(fig) -> str:
    """A description of ``fig`` in words, for a screen reader (the figure's alt text).

    Frames, points and rotation axes drawn by this module describe themselves with their numbers
    ("frame b: x_b points to (0.87, 0.50, 0.00), ...") and the view they are seen from; any other
    plot is described by its titles, axis labels and legend.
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
        elif hasattr(ax, "elev"):
            parts.append(f"seen from elevation {ax.elev:.0f}°, azimuth {ax.azim:.0f}°")
        panels.append(words[0] + (": " + "; ".join(parts) if parts else ""))
    text = ". ".join(panels) + "." if panels else "An empty figure."
    return text.replace("$", "").replace("\\", "")


# --------------------------------------------------------------------------------------------
# Frames, points, axes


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
    ax.view_init(*PREFERRED_VIEW)
    ticks = [-1.0, 0.0, 1.0] if limit >= 1.0 else [-limit / 2, 0.0, limit / 2]
    ax.set_xticks(ticks)
    ax.set_yticks(ticks)
    ax.set_zticks(ticks)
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
               alpha: float = 1.0, linestyle: str = "-", reference: bool = False):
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
    reference : bool
        The frame others are compared with: :data:`REFERENCE_SCALE` times longer and faint, so
        that an axis of another frame lying on one of its axes leaves its head in view.

    Returns
    -------
    ax
    """
    R = np.eye(3) if R is None else as_matrix(R, "R")
    if R.shape != (3, 3):
        raise ValueError(f"draw_frame draws one frame: expected R of shape (3, 3), got {R.shape}")
    o = as_vector(origin, "origin")
    if reference:
        scale, alpha = scale * REFERENCE_SCALE, min(alpha, REFERENCE_ALPHA)
    ax = new_axes(ax) if ax is None else ax
    for i, (name, color) in enumerate(zip("xyz", AXIS_COLORS, strict=True)):
        _arrow(ax, o, scale * R[:, i], color, f"${name}_{{{label}}}$" if label else f"${name}$",
               alpha=alpha, linestyle=linestyle)
    names = [f"{n}_{label}" if label else n for n in "xyz"]
    where = f" at {_vec(o)}" if np.any(o) else ""
    _describe(ax, (f"frame {label}" if label else "a frame") + where + ": " + ", ".join(
        f"{n} points to {_vec(R[:, i])}" for i, n in enumerate(names)))
    _layout(ax)
    return ax


def draw_frames(Rs, labels=None, overlay: bool = False, titles=None):
    """Several frames, side by side (one axis each) or overlaid on one axis.

    Side by side, each panel shows the world frame (x, y, z) as a reference under its frame,
    except a panel whose frame is the world frame itself.

    Parameters
    ----------
    Rs : sequence of array_like, shape (3, 3)
    labels : sequence of str, optional
        Frame names; a frame other than the world needs one (its axes would read x, y, z twice).
    overlay : bool
        Draw all on one axis, the first solid and the others dashed.
    titles : sequence of str, optional
        Panel titles (side by side only).

    Returns
    -------
    list of axes (one element when ``overlay``)
    """
    import matplotlib.pyplot as plt

    Rs = [as_matrix(R, "R") for R in Rs]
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
        if not np.allclose(R, np.eye(3)):
            if not lab:
                raise ValueError(f"draw_frames: frame {k + 1} is not the world frame and has no label; "
                                 "give it one (labels=[...]) so that its axes do not read x, y, z")
            draw_frame(np.eye(3), ax, reference=True)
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
    ax.scatter(*x, color=color, s=MARKER_SIZE)
    _records(ax, "points").append(x)
    up = np.array([0.0, 0.0, 0.2])
    if label:
        _add_label(ax, x, up, label, color)
    _describe(ax, f"point {label} at {_vec(x)}" if label else f"a point at {_vec(x)}")
    if image is not None:
        y = as_vector(image, "image")
        ax.scatter(*y, color=color, marker="^", s=40)
        _records(ax, "points").append(y)
        # the arc between them, drawn on the sphere through both
        t = np.linspace(0.0, 1.0, 30)[:, None]
        path = (1 - t) * x + t * y
        r = (1 - t) * np.linalg.norm(x) + t * np.linalg.norm(y)
        n = np.linalg.norm(path, axis=1, keepdims=True)
        path = np.where(n > 1e-12, path / np.where(n > 1e-12, n, 1) * r, path)
        ax.plot(*path.T, ":", color=color)
        if label:
            _add_label(ax, y, up, label + "'", color)
        _describe(ax, f"moved to {_vec(y)} (dotted arc)")
    _layout(ax)
    return ax


def _fit(ax, points, pad: float = 0.12) -> None:
    """Equal limits on the three axes that just hold ``points`` (a cube around their box)."""
    points = np.asarray(points, float)
    low, high = points.min(axis=0), points.max(axis=0)
    center, half = (low + high) / 2, (1 + pad) * (high - low).max() / 2
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)


def _perpendicular(v) -> np.ndarray:
    """A unit vector perpendicular to the unit vector ``v``."""
    helper = np.eye(3)[np.argmin(np.abs(v))]
    u = np.cross(v, helper)
    return u / np.linalg.norm(u)


def _arc(ax, center, u, w, radius, angle, color, label="", **style):
    """The arc ``center + radius (cos t u + sin t w)``, t from 0 to ``angle``, with a chevron at its
    end showing the sense (from ``u`` towards ``w``), and ``label`` beside its middle."""
    t = np.linspace(0.0, angle, 60)[:, None]
    path = center + radius * (np.cos(t) * u + np.sin(t) * w)
    ax.plot(*path.T, color=color, **style)
    _records(ax, "arcs").append((np.asarray(u, float), np.asarray(w, float)))
    _records(ax, "keep_clear").extend(path[::6])
    end, tangent = path[-1], -np.sin(angle) * u + np.cos(angle) * w
    normal = np.cos(angle) * u + np.sin(angle) * w
    size = 0.14 * max(radius, 0.3)
    for side in (1, -1):
        wing = end - size * tangent + side * 0.5 * size * normal
        ax.plot(*np.stack([wing, end]).T, color=color, linewidth=style.get("linewidth", 1.5))
    if label:
        middle = center + 1.25 * radius * (np.cos(angle / 2) * u + np.sin(angle / 2) * w)
        _add_label(ax, center, middle - center, label, color, steps=(1.0, 1.25, 0.7))


def draw_rotation_axis(R, ax=None, label: str = ""):
    """A rotation drawn as its axis ``v`` (a black arrow: the direction matters), an arc around it
    showing the sense of rotation (right hand: thumb along ``v``), the world frame and the
    rotated frame. ``v`` and the angle come from :func:`orientlab.axis_angle_from_matrix`."""
    from .axis_angle import axis_angle_from_matrix

    axis, angle = axis_angle_from_matrix(R)
    ax = new_axes(ax, title=f"rotation by {np.degrees(angle):.1f}° about v")
    draw_frame(np.eye(3), ax, reference=True)
    draw_frame(R, ax, label=label)
    ax.plot(*np.stack([-1.1 * axis, np.zeros(3)]).T, color="black", linestyle=":", linewidth=1.5)
    _arrow(ax, np.zeros(3), 1.5 * axis, "black", "$v$", linewidth=2)
    u = _perpendicular(axis)
    _arc(ax, 1.15 * axis, u, np.cross(axis, u), 0.3, angle, "black", "$\\phi$", linewidth=1.5)
    _describe(ax, f"rotation axis v = {_vec(axis)} (black arrow), angle {np.degrees(angle):.1f}°, "
                  "turning counter-clockwise seen from the tip of v (arc with an arrowhead)")
    _layout(ax)
    return ax


# --------------------------------------------------------------------------------------------
# Rodrigues' construction


RODRIGUES_PARTS = ("x_par", "x_perp", "v_cross_x", "Rx")


def rodrigues_parts(axis, angle, x) -> dict:
    r"""The pieces of Rodrigues' construction (lecture, *Other representations – Axis angle*):
    :math:`x_\parallel = v v^T x`, :math:`x_\perp = x - x_\parallel`, :math:`v \times x` and
    :math:`R x = x_\parallel + \cos\phi\, x_\perp + \sin\phi\, (v \times x)`, for a unit ``axis`` v.

    Returns
    -------
    dict with keys ``x_par``, ``x_perp``, ``v_cross_x``, ``Rx``, each an ndarray of shape (3,)
    """
    v, x = _unit_axis(axis), as_vector(x, "x")
    x_par = v * (v @ x)
    return {"x_par": x_par, "x_perp": x - x_par, "v_cross_x": np.cross(v, x),
            "Rx": x_par + np.cos(angle) * (x - x_par) + np.sin(angle) * np.cross(v, x)}


def _unit_axis(axis) -> np.ndarray:
    v = as_vector(axis, "axis")
    if abs(np.linalg.norm(v) - 1.0) > 1e-9:
        raise ValueError(f"Rodrigues' construction needs a unit axis, got |axis| = {np.linalg.norm(v):.6g}")
    return v


def _check_rodrigues_parts(v, angle, x, parts) -> dict:
    """``parts`` as arrays, if they are Rodrigues' construction for (v, angle, x); else ValueError
    naming the first relation that fails."""
    missing = [k for k in RODRIGUES_PARTS if k not in parts]
    if missing:
        raise ValueError(f"draw_rodrigues: parts lacks {', '.join(missing)}")
    p = {k: as_vector(parts[k], k) for k in RODRIGUES_PARTS}
    tol = 1e-9 * max(1.0, np.linalg.norm(x))
    relations = [
        ("x_par + x_perp = x", p["x_par"] + p["x_perp"] - x),
        ("x_par is along v", np.cross(v, p["x_par"])),
        ("x_perp is across v (v . x_perp = 0)", np.atleast_1d(v @ p["x_perp"])),
        ("v_cross_x = v x x", p["v_cross_x"] - np.cross(v, x)),
        ("Rx = x_par + cos(phi) x_perp + sin(phi) v x x",
         p["Rx"] - p["x_par"] - np.cos(angle) * p["x_perp"] - np.sin(angle) * p["v_cross_x"]),
    ]
    for name, residual in relations:
        if np.abs(residual).max() > tol:
            raise ValueError(f"draw_rodrigues: the parts are not Rodrigues' construction: {name} "
                             f"fails by {np.abs(residual).max():.3g}")
    return p


def draw_rodrigues(axis, angle, x, parts=None, ax=None):
    r"""Rodrigues' construction of :math:`R x` (lecture, *Other representations – Axis angle*).

    The directed axis ``v`` (black arrow, dotted behind the origin), the point ``x``, its part
    along the axis :math:`x_\parallel = v v^T x` (purple) and across it :math:`x_\perp` (orange,
    from the tip of :math:`x_\parallel`), :math:`v \times x` (teal, the same length as
    :math:`x_\perp`, a quarter turn ahead of it), the circle the tip of ``x`` travels (dotted), the
    arc of the angle :math:`\phi` with its sense, the turned part
    :math:`\cos\phi\, x_\perp + \sin\phi\, v \times x` (orange, dashed) and
    :math:`R x = x_\parallel + \cos\phi\, x_\perp + \sin\phi\, v \times x` (black, dashed).

    Parameters
    ----------
    axis : array_like, shape (3,)
        Unit axis v (the formula needs |v| = 1).
    angle : float
        phi, radians.
    x : array_like, shape (3,)
    parts : mapping, optional
        ``x_par``, ``x_perp``, ``v_cross_x``, ``Rx`` as computed elsewhere (e.g. the sympy
        derivation evaluated at numbers); drawn as given after checking that they are the
        construction for (axis, angle, x). Default: :func:`rodrigues_parts`.
    """
    import matplotlib.pyplot as plt

    v, x = _unit_axis(axis), as_vector(x, "x")
    p = _check_rodrigues_parts(v, angle, x, rodrigues_parts(v, angle, x) if parts is None else parts)
    size = max(np.linalg.norm(x), 1.0)
    if ax is None:
        ax = plt.figure(figsize=(5.6, 5.4)).add_subplot(projection="3d")
    new_axes(ax, limit=1.05 * size, title=r"$Rx = x_\parallel + \cos\phi\; x_\perp + \sin\phi\;(v \times x)$")
    foot, r = p["x_par"], np.linalg.norm(p["x_perp"])
    tip, tail = (max(foot @ v, 0.0) + 0.5 * size) * v, (min(foot @ v, 0.0) - 0.3 * size) * v
    ax.plot(*np.stack([tail, np.zeros(3)]).T, color="black", linestyle=":", linewidth=1.5)
    _arrow(ax, np.zeros(3), tip, "black", "$v$", linewidth=2)
    _arrow(ax, np.zeros(3), x, "black", "$x$", linewidth=2)
    _arrow(ax, np.zeros(3), p["Rx"], "black", "$Rx$", linewidth=2, linestyle="--")
    _arrow(ax, np.zeros(3), foot, "tab:purple", "", linewidth=4)
    _arrow(ax, foot, p["x_perp"], "tab:orange", "", linewidth=2)
    _arrow(ax, foot, p["v_cross_x"], "teal", r"$v \times x$", linewidth=2)
    _arrow(ax, foot, p["Rx"] - foot, "tab:orange", "", linewidth=2, linestyle="--")
    if r > 1e-12:
        u, w = p["x_perp"] / r, p["v_cross_x"] / r
        t = np.linspace(0, 2 * np.pi, 120)[:, None]
        ax.plot(*(foot + r * (np.cos(t) * u + np.sin(t) * w)).T, color="gray", linestyle=":", linewidth=1)
        corner = 0.12 * size
        ax.plot(*np.stack([foot - corner * v, foot - corner * v + corner * u, foot + corner * u]).T,
                color="gray", linewidth=1)
        _arc(ax, foot, u, w, 0.45 * r, angle, "tab:orange", r"$\phi$", linewidth=1.5)
        # the labels of the two parts beside their arrows' middles, off the construction
        _add_label(ax, 0.5 * foot, -0.22 * size * u, r"$x_\parallel$", "tab:purple", steps=(1.0, 1.4, 0.7))
        _add_label(ax, foot + 0.6 * p["x_perp"], -0.15 * size * v, r"$x_\perp$", "tab:orange",
                   steps=(1.0, 1.5, -1.0))
        _fit(ax, [np.zeros(3), tip, tail, x, p["Rx"], foot + r * u, foot - r * u,
                  foot + r * w, foot - r * w])
    _describe(ax, f"Rodrigues' construction: unit axis v = {_vec(v)} (arrow), x = {_vec(x)}; "
                  f"along v x_par = {_vec(foot)}, across v x_perp = {_vec(p['x_perp'])} from the tip of "
                  f"x_par, v × x = {_vec(p['v_cross_x'])} beside it; x_perp turned by phi = "
                  f"{np.degrees(angle):.0f}° towards v × x (dashed) gives Rx = {_vec(p['Rx'])} (dashed)")
    _layout(ax)
    return ax


# --------------------------------------------------------------------------------------------
# Displaying: an image with alt text; a view the mouse turns; the roll-pitch-yaw sliders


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


def _figure_of(picture):
    """The Figure of a Figure, an Axes, or a list of Axes (what the drawing functions return)."""
    if isinstance(picture, (list, tuple)):
        picture = picture[0]
    return getattr(picture, "figure", picture)


def _turning_bundle(fig) -> dict:
    """``fig`` on a matplotlib widget (ipympl) canvas that the mouse turns, with the picture and
    its alt text beside it for a notebook opened without the widget (saved, untrusted)."""
    from ipympl.backend_nbagg import Canvas, FigureManager

    canvas = fig.canvas if isinstance(fig.canvas, Canvas) else Canvas(fig)
    if not hasattr(canvas, "manager") or canvas.manager is None:
        FigureManager(canvas, 0)
    canvas.header_visible = False
    canvas.footer_visible = False
    canvas.resizable = False
    canvas.toolbar_visible = False
    bundle = canvas._repr_mimebundle_()
    bundle.update(figure_bundle(fig))
    return bundle


def turnable(picture):
    """Show a 3D picture with a button that lets the mouse turn it (JupyterLab, ipympl).

    The picture is first shown as an image with alt text (as every figure of the workbook is);
    pressing "turn with the mouse" puts the same figure on a matplotlib widget canvas, which a
    drag turns; pressing it again puts back an image of the view as turned. A notebook saved or
    run headless keeps an image with its alt text. Outside a kernel the figure is left to
    ``plt.show()``. Returns None.

    Parameters
    ----------
    picture : Figure, Axes or list of Axes
        What a drawing function of this module returned.
    """
    import matplotlib.pyplot as plt

    fig = _figure_of(picture)
    if not _live_kernel():
        return None
    import ipywidgets as widgets
    from IPython.display import display

    plt.close(fig)                      # shown here, not again by the inline backend
    button = widgets.ToggleButton(value=False, description="turn with the mouse", icon="refresh",
                                  tooltip="Press, then drag the picture to turn it; press again to keep "
                                          "an image of the view", layout=widgets.Layout(width="auto"))
    display(button)
    handle = display(figure_bundle(fig), raw=True, display_id=True)

    def toggle(change):
        try:
            handle.update(_turning_bundle(fig) if change["new"] else figure_bundle(fig), raw=True)
        except ImportError:
            button.value, button.disabled = False, True
            button.description = "needs ipympl (pip install ipympl)"

    button.observe(toggle, names="value")
    return None


def rpy_picture(roll: float, pitch: float, yaw: float, ned: bool = True):
    """The body frame of ``matrix_from_rpy(roll, pitch, yaw)`` (degrees) over the world frame
    (faint, longer), in North-East-Down by default. Returns the Figure."""
    from .euler import matrix_from_rpy

    R = matrix_from_rpy(roll, pitch, yaw, degrees=True)
    ax = new_axes(title=f"roll {roll:.0f}, pitch {pitch:.0f}, yaw {yaw:.0f} deg", ned=ned)
    draw_frame(np.eye(3), ax, label="w", reference=True)
    draw_frame(R, ax, label="b")
    return ax.figure


def rpy_explorer(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0, ned: bool = True):
    """Sliders for roll, pitch and yaw (degrees) that redraw the body frame (:func:`rpy_picture`).

    Drawn in North-East-Down by default (z down, as the lecture's navigation frame), so a positive
    pitch shows the nose (x_b) going up.

    The picture is an ordinary image output that the sliders update in place, so a saved notebook,
    or one executed headless (nbclient, nbval), keeps the last picture. Outside a kernel (a script)
    the frame is drawn once for the given angles. Returns None.
    """
    import matplotlib.pyplot as plt

    if not _live_kernel():
        rpy_picture(roll, pitch, yaw, ned)
        plt.show()
        return None
    import ipywidgets as widgets
    from IPython.display import display

    def picture(**angles):
        fig = rpy_picture(ned=ned, **angles)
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
