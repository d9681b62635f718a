"""Every figure the workbook draws, measured as drawn: each arrow visible and apart from the others
in the figure's own view, labels clear of point markers, compared lines told apart by more than
colour, one unit per axis and title.

The arrows are read back from the artists matplotlib drew (quiver's Line3DCollection) and
projected with the projection matplotlib drew them with (``ax.M`` after a draw, through
``proj3d.proj_transform`` and ``transData``), not from what orientlab.plot meant to draw.
"""

import matplotlib

matplotlib.use("Agg")

from pathlib import Path  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import nbformat  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import label_boxes  # noqa: E402
from mpl_toolkits.mplot3d import proj3d  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Path3DCollection  # noqa: E402

import orientlab as ol  # noqa: E402
from orientlab import plot  # noqa: E402

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"

#: What "visible" means here (orientlab.plot aims at stricter targets, so a view it chose passes).
MIN_FORESHORTENING = 0.3   # screen length over the longest the arrow can look
MIN_SEPARATION_DEG = 10.0  # screen angle between two arrows from one point
SAME_LINE_DEG = 1.0        # arrows this close in space lie on one line ...
MIN_LENGTH_DIFFERENCE = 0.15  # ... and are both seen only if their lengths differ this much
MIN_GAP_PX = 6.0           # nearly parallel arrows from different points


#: Figures the notebooks drew, kept open for the tests of this module (closing one turns its
#: canvas into a bare FigureCanvasBase that cannot draw).
KEEP: set = set()


@pytest.fixture(autouse=True)
def close_figures():
    yield
    for num in set(plt.get_fignums()) - KEEP:
        plt.close(num)


def drawn_arrows(ax):
    """(start, vector, colour) of every quiver arrow on ``ax``: the shaft of each Line3DCollection
    is its first segment, and the tip is the point its head strokes start from."""
    arrows = []
    for c in ax.collections:
        if not isinstance(c, Line3DCollection):
            continue
        segs = np.asarray(c._segments3d, dtype=float)
        if segs.shape[0] != 3:
            continue
        shaft = segs[0]
        k = 0 if np.allclose(segs[1][0], shaft[0]) else 1
        tip, tail = shaft[k], shaft[1 - k]
        arrows.append((tail, tip - tail, tuple(np.round(c.get_edgecolor()[0][:3], 3))))
    return arrows


def _screen(ax, points):
    x, y, _ = proj3d.proj_transform(*np.asarray(points, float).reshape(-1, 3).T, ax.M)
    return ax.transData.transform(np.column_stack([x, y]))


def _angle(a, b):
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)),
                                              -1, 1))))


def _gap(p, d, q, e):
    def to_segment(x, a, u):
        t = np.clip(np.dot(x - a, u) / np.dot(u, u), 0, 1)
        return np.linalg.norm(x - a - t * u)
    return min(to_segment(p, q, e), to_segment(p + d, q, e), to_segment(q, p, d), to_segment(q + e, p, d))


def arrow_problems(ax, drawn: bool = False) -> list[str]:
    """What hides an arrow in ``ax`` as drawn (``drawn``: the figure was just drawn, as it is):
    too short on the screen, or on top of another."""
    if not drawn:
        ax.figure.canvas.draw()
    arrows = drawn_arrows(ax)
    problems = []
    starts = np.array([a[0] for a in arrows])
    vecs = np.array([a[1] for a in arrows])
    p0 = _screen(ax, starts)
    d = _screen(ax, starts + vecs) - p0
    jac = (_screen(ax, 1e-3 * np.eye(3)) - _screen(ax, np.zeros(3))) / 1e-3
    widest = np.linalg.svd(jac, compute_uv=False)[0]
    name = lambda i: f"arrow {i} {np.round(vecs[i], 2)} from {np.round(starts[i], 2)}"  # noqa: E731
    for i in range(len(arrows)):
        seen = np.linalg.norm(d[i]) / (np.linalg.norm(vecs[i]) * widest)
        if seen < MIN_FORESHORTENING:
            problems.append(f"{name(i)} shows {seen:.0%} of its length")
    for i in range(len(arrows)):
        for j in range(i + 1, len(arrows)):
            apart, on_screen = _angle(vecs[i], vecs[j]), _angle(d[i], d[j])
            li, lj = np.linalg.norm(d[i]), np.linalg.norm(d[j])
            if np.allclose(starts[i], starts[j]):
                if apart < SAME_LINE_DEG:
                    if abs(li - lj) < MIN_LENGTH_DIFFERENCE * max(li, lj):
                        problems.append(f"{name(i)} and {name(j)} lie on one line with one length")
                elif on_screen < min(MIN_SEPARATION_DEG, apart / 2):
                    problems.append(f"{name(i)} and {name(j)} are {apart:.0f}° apart in space but "
                                    f"{on_screen:.1f}° on the screen")
            elif on_screen < MIN_SEPARATION_DEG and _gap(p0[i], d[i], p0[j], d[j]) < MIN_GAP_PX:
                problems.append(f"{name(i)} lies on {name(j)} on the screen")
    return problems


def marker_boxes(ax):
    """(x0, y0, x1, y1) of every scatter marker on ``ax``, in display pixels."""
    boxes = []
    for c in ax.collections:
        if isinstance(c, Path3DCollection):
            xs, ys, zs = c._offsets3d
            r = np.sqrt(c.get_sizes()[0]) / 2 * ax.figure.dpi / 72
            for cx, cy in _screen(ax, np.column_stack([xs, ys, zs])):
                boxes.append((cx - r, cy - r, cx + r, cy + r))
    return boxes


def label_problems(ax) -> list[str]:
    boxes, markers = label_boxes(ax), marker_boxes(ax)
    found = [f"labels {a!r} and {b!r} overlap" for i, (a, ba) in enumerate(boxes) for b, bb in boxes[i + 1:]
             if ba.overlaps(bb)]
    found += [f"label {t!r} lies on a point marker" for t, b in boxes for m in markers
              if b.x0 < m[2] and m[0] < b.x1 and b.y0 < m[3] and m[1] < b.y1]
    return found


# ---------------------------------------------------------------------------------------------
# The check itself finds what the issue found


def test_the_check_finds_y_b_hidden_behind_z_from_the_old_fixed_view():
    """02's Rz(30°) panel seen from elevation 30°, azimuth -60° (the view every panel had): y_b
    projects onto the screen line of z. The check must say so, or it proves nothing."""
    (ax,) = plot.draw_frames([ol.rot_z(np.radians(30))], labels=["b"])
    ax.view_init(30, -60)
    problems = arrow_problems(ax)
    hidden = [p for p in problems if "[-0.5" in p and "90° apart in space but 0.0° on the screen" in p]
    assert len(hidden) == 2, problems          # behind the world's z and behind z_b


def test_the_check_finds_a_label_on_a_point():
    ax = plot.new_axes()
    ax.scatter(0.5, 0.5, 0.5, s=30)
    ax.text(0.5, 0.5, 0.5, "p")
    assert label_problems(ax) == ["label 'p' lies on a point marker"]


# ---------------------------------------------------------------------------------------------
# The workbook's figures, as the notebooks draw them


def _is_3d(ax) -> bool:
    return ax.name == "3d"


def _run_cell(source: str, name: str, namespace: dict) -> str:
    """Run a cell as a kernel would (its last expression's value shown); what it prints and shows."""
    import ast
    import contextlib
    import io

    tree = ast.parse(source)
    last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(tree, name, "exec"), namespace)
        if last is not None:
            value = eval(compile(ast.Expression(last.value), name, "eval"), namespace)
            if value is not None and not source.rstrip().endswith(";"):
                print(repr(value))
    return out.getvalue()


def _notebook_runs():
    """(notebook, cell number, figure) for every figure a cell of a source notebook leaves, and
    (notebook, cell number, text) for what each cell prints or shows, running the notebook's code
    cells in order in one namespace (as a kernel would)."""
    figures, printed = [], []
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        namespace: dict = {"display": lambda *objects, **kwargs: [print(repr(o)) for o in objects]}
        for k, cell in enumerate(nb.cells):
            if cell.cell_type != "code":
                continue
            before = set(plt.get_fignums())
            printed.append((path.stem, k, _run_cell(cell.source, f"{path.stem}[{k}]", namespace)))
            for num in sorted(set(plt.get_fignums()) - before):
                figures.append((path.stem, k, plt.figure(num)))
    return figures, printed


@pytest.fixture(scope="module")
def notebook_runs():
    figures, printed = _notebook_runs()
    KEEP.update(fig.number for _, _, fig in figures)
    yield figures, printed
    KEEP.clear()
    plt.close("all")


@pytest.fixture(scope="module")
def notebook_figures(notebook_runs):
    return notebook_runs[0]


def test_no_printed_array_shows_minus_zero(notebook_runs):
    """04's heading printout showed [ 1.  0. -0.]: rounding keeps the sign of -1e-17."""
    import re

    found = [(nb, k, m.group(0)) for nb, k, text in notebook_runs[1]
             for m in re.finditer(r"-0\.(?!\d*[1-9])\d*", text)]
    assert found == []


def test_the_notebooks_draw_the_figures_this_test_looks_at(notebook_figures):
    drawn = {(nb[:2], len([a for a in fig.axes if _is_3d(a)])) for nb, _, fig in notebook_figures}
    assert {("02", 3), ("03", 1), ("05", 1)} <= drawn, drawn
    assert sum(1 for nb, _, fig in notebook_figures if nb.startswith("05")) >= 2


def test_every_arrow_of_every_notebook_figure_is_visible(notebook_figures):
    problems = [f"{nb} cell {k} panel {i + 1}: {p}" for nb, k, fig in notebook_figures
                for i, ax in enumerate(fig.axes) if _is_3d(ax) for p in arrow_problems(ax)]
    assert problems == []


def test_no_label_of_a_notebook_figure_covers_another_or_a_point(notebook_figures):
    problems = [f"{nb} cell {k} panel {i + 1}: {p}" for nb, k, fig in notebook_figures
                for i, ax in enumerate(fig.axes) if _is_3d(ax) for p in label_problems(ax)]
    assert problems == []


def _compared_lines(ax):
    return [ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def test_compared_lines_differ_in_style_not_only_in_colour(notebook_figures):
    """Wherever a plot compares lines (it has a legend), each has its own line style or marker, and
    a marker is big enough to see (legend markers of 2 px were not)."""
    compared = [(nb, k, ax) for nb, k, fig in notebook_figures for ax in fig.axes
                if not _is_3d(ax) and len(_compared_lines(ax)) > 1]
    assert {nb[:2] for nb, _, _ in compared} >= {"03", "04"}
    for nb, k, ax in compared:
        lines = _compared_lines(ax)
        styles = [(ln.get_linestyle(), ln.get_marker()) for ln in lines]
        assert len(set(styles)) == len(styles), f"{nb} cell {k}: {styles}"
        for ln in lines:
            if ln.get_marker() not in ("None", None, ""):
                assert ln.get_markersize() >= 4, f"{nb} cell {k}: marker of {ln.get_label()!r}"


ANGLE_WORDS = {"deg": ("°", "deg"), "rad": ("rad",)}


def _units(text):
    return {unit for unit, words in ANGLE_WORDS.items() if any(w in text for w in words)}


def test_each_plot_has_one_angle_unit_and_its_data_is_in_it(notebook_figures):
    """A title in degrees over axes in radians was 04's gimbal-lock plot. Every 2D plot that names
    an angle unit names one, and an axis labelled in degrees spans more than a radian's 2 pi."""
    for nb, k, fig in notebook_figures:
        for ax in fig.axes:
            if _is_3d(ax):
                continue
            texts = [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
            units = set().union(*(_units(t) for t in texts))
            assert len(units) <= 1, f"{nb} cell {k}: {texts}"
            for label, data in ((ax.get_xlabel(), [ln.get_xdata() for ln in ax.get_lines()]),
                                (ax.get_ylabel(), [ln.get_ydata() for ln in ax.get_lines()])):
                if "deg" in _units(label) and data:
                    span = np.ptp(np.concatenate([np.asarray(d, float) for d in data]))
                    assert span > 2 * np.pi, f"{nb} cell {k}: {label!r} but the data span {span:.2f}"


# ---------------------------------------------------------------------------------------------
# The roll-pitch-yaw picture at the 48 combinations of the label test


ANGLES = [(r, p, y) for r in (0, 20, 90) for p in (0, 10, 45, 90) for y in (0, 45, 90, 180)]


@pytest.mark.parametrize("roll, pitch, yaw", ANGLES)
def test_every_arrow_of_the_rpy_picture_is_visible(roll, pitch, yaw):
    (ax,) = plot.rpy_picture(roll, pitch, yaw).axes
    assert label_problems(ax) == []               # draws the figure
    assert arrow_problems(ax, drawn=True) == []


# ---------------------------------------------------------------------------------------------
# Rodrigues' construction


def _sympy_parts(v, angle, x):
    """The quantities of 05's derivation (x_par = v v^T x, x_perp, v x x, Rx) at numbers."""
    import sympy as sp

    v1, v2, v3, phi = sp.symbols("v1 v2 v3 phi", real=True)
    xs = sp.Matrix(sp.symbols("x1 x2 x3", real=True))
    vv = sp.Matrix([v1, v2, v3])
    x_par = vv * (vv.T * xs)
    x_perp = xs - x_par
    Rx = x_par + sp.cos(phi) * x_perp + sp.sin(phi) * vv.cross(xs)
    at = {**dict(zip(vv, v, strict=True)), **dict(zip(xs, x, strict=True)), phi: angle}
    return {name: np.array(expr.subs(at), dtype=float).ravel()
            for name, expr in [("x_par", x_par), ("x_perp", x_perp), ("v_cross_x", vv.cross(xs)), ("Rx", Rx)]}


V = np.array([0.25, 0.15, 1.0]) / np.linalg.norm([0.25, 0.15, 1.0])
X = np.array([1.25, -0.35, 0.75])
PHI = 1.9


def _has_arrow(arrows, start, vector):
    return any(np.allclose(s, start) and np.allclose(d, vector) for s, d, _ in arrows)


def test_rodrigues_figure_draws_the_derivations_quantities():
    parts = _sympy_parts(V, PHI, X)
    ax = plot.draw_rodrigues(V, PHI, X, parts)
    arrows = drawn_arrows(ax)
    foot = parts["x_par"]
    assert _has_arrow(arrows, np.zeros(3), X)
    assert _has_arrow(arrows, np.zeros(3), foot)
    assert _has_arrow(arrows, foot, parts["x_perp"])
    assert _has_arrow(arrows, foot, parts["v_cross_x"])
    assert _has_arrow(arrows, foot, parts["Rx"] - foot)
    assert _has_arrow(arrows, np.zeros(3), parts["Rx"])
    assert np.allclose(parts["Rx"], ol.matrix_from_axis_angle(V, PHI) @ X)
    # the axis is directed: one arrow along +v, longer than x_par
    along = [d for s, d, _ in arrows if np.allclose(s, 0) and _angle(d, V) < 1e-6]
    assert max(np.linalg.norm(d) for d in along) > np.linalg.norm(foot) + 0.5
    texts = {t.get_text() for t in ax.texts}
    assert {"$v$", "$x$", r"$x_\parallel$", r"$x_\perp$", r"$v \times x$", "$Rx$", r"$\phi$"} <= texts
    assert arrow_problems(ax) == [] and label_problems(ax) == []


def test_rodrigues_arc_turns_from_x_perp_towards_v_cross_x_by_phi():
    parts = plot.rodrigues_parts(V, PHI, X)
    ax = plot.draw_rodrigues(V, PHI, X)
    foot, r = parts["x_par"], np.linalg.norm(parts["x_perp"])
    arcs = [np.array(ln.get_data_3d()).T - foot for ln in ax.get_lines() if len(ln.get_xdata()) == 60]
    (arc,) = [a for a in arcs if np.allclose(np.linalg.norm(a, axis=1), 0.45 * r)]
    assert _angle(arc[0], parts["x_perp"]) < 1e-4
    assert _angle(arc[-1], parts["Rx"] - foot) < 1e-4
    assert np.isclose(_angle(arc[0], arc[-1]), np.degrees(PHI))
    assert np.dot(arc[1] - arc[0], parts["v_cross_x"]) > 0      # it starts towards v x x


def test_rodrigues_figure_refuses_parts_that_are_not_the_construction():
    parts = _sympy_parts(V, PHI, X)
    swapped = {**parts,
               "Rx": parts["x_par"] + np.sin(PHI) * parts["x_perp"] + np.cos(PHI) * parts["v_cross_x"]}
    with pytest.raises(ValueError, match="Rx = x_par"):
        plot.draw_rodrigues(V, PHI, X, swapped)
    with pytest.raises(ValueError, match="unit axis"):
        plot.draw_rodrigues([1.0, 1.0, 0.0], PHI, X)


def test_rotation_axis_is_directed_and_shows_the_sense():
    R = ol.matrix_from_axis_angle([1.0, 1.0, 0.3], 2.0)
    ax = plot.draw_rotation_axis(R, label="b")
    axis, angle = ol.axis_angle_from_matrix(R)
    assert any(np.allclose(s, 0) and _angle(d, axis) < 1e-6 for s, d, _ in drawn_arrows(ax))
    arc = [np.array(ln.get_data_3d()).T for ln in ax.get_lines() if len(ln.get_xdata()) == 60][0]
    center = 1.15 * axis
    turn = np.cross(arc[0] - center, arc[1] - center)
    assert np.dot(turn, axis) > 0                       # counter-clockwise seen from the tip of v
    assert arrow_problems(ax) == [] and label_problems(ax) == []
