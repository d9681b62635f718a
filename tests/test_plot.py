import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import label_boxes  # noqa: E402

import orientlab as ol  # noqa: E402
from orientlab import plot  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def test_draw_frame_draws_three_labelled_axes_along_the_columns():
    R = ol.rot_z(0.5)
    ax = plot.draw_frame(R, label="c")
    assert len(ax.collections) == 3                       # three arrows
    texts = [t.get_text() for t in ax.texts]
    assert texts == ["$x_{c}$", "$y_{c}$", "$z_{c}$"]
    # the x label sits along the first column
    pos = np.array(ax.texts[0].get_position_3d())
    assert np.allclose(pos / np.linalg.norm(pos), R[:, 0])


def test_a_rotated_frame_side_by_side_needs_a_name():
    """01's reflection panel had an empty label: its axes read x, y, z beside the world's x, y, z."""
    with pytest.raises(ValueError, match="has no label"):
        plot.draw_frames([np.eye(3), np.diag([1.0, 1.0, -1.0])], labels=["", ""])


def test_a_reference_frame_is_longer_and_faint():
    ax = plot.draw_frame(np.eye(3), label="a", reference=True)
    shaft = np.asarray(ax.collections[0]._segments3d)[0]
    assert np.isclose(np.abs(shaft).max(), plot.REFERENCE_SCALE)
    assert ax.collections[0].get_alpha() == plot.REFERENCE_ALPHA


def test_the_view_is_kept_where_it_shows_everything_and_turned_where_not():
    (ax,) = plot.draw_frames([ol.rot_x(np.radians(30))], labels=["b"])
    assert (ax.elev, ax.azim) == plot.PREFERRED_VIEW
    (ax,) = plot.draw_frames([ol.rot_z(np.radians(30))], labels=["b"])
    assert (ax.elev, ax.azim) != plot.PREFERRED_VIEW
    assert plot._view_margin(ax, ax.get_proj()) >= 1


def test_draw_frame_onto_given_axis_and_rejects_batches():
    ax = plot.new_axes()
    assert plot.draw_frame(np.eye(3), ax) is ax
    with pytest.raises(ValueError, match="one frame"):
        plot.draw_frame(np.stack([np.eye(3)] * 2))
    with pytest.raises(ValueError, match="3x3 matrix"):
        plot.draw_frame(np.eye(2))


def test_draw_frames_side_by_side_and_overlaid():
    axes = plot.draw_frames([np.eye(3), ol.rot_x(1.0)], labels=["a", "b"], titles=["A", "B"])
    assert len(axes) == 2 and axes[1].get_title() == "B"
    # the world frame is the reference under the rotated frame, not drawn twice under itself
    assert [t.get_text() for t in axes[0].texts] == ["$x_{a}$", "$y_{a}$", "$z_{a}$"]
    assert [t.get_text() for t in axes[1].texts] == ["$x$", "$y$", "$z$", "$x_{b}$", "$y_{b}$", "$z_{b}$"]
    (ax,) = plot.draw_frames([np.eye(3), ol.rot_x(1.0)], overlay=True)
    assert len(ax.collections) == 6


def test_draw_point_and_image():
    ax = plot.draw_point([1.0, 0, 0], label="x", image=[0, 1.0, 0])
    assert len(ax.collections) == 2 and len(ax.lines) == 1
    path = np.array(ax.lines[0].get_data_3d())
    assert np.allclose(np.linalg.norm(path, axis=0), 1.0)  # the arc stays on the unit sphere


def test_draw_rotation_axis_title_has_the_angle():
    ax = plot.draw_rotation_axis(ol.matrix_from_axis_angle([0, 0, 1], np.pi / 3))
    assert "60.0°" in ax.get_title()


def test_rpy_explorer_static_fallback():
    assert plot.rpy_explorer(10, 20, 30) is None
    assert plt.get_fignums()


def test_ned_axes_point_z_down_and_stay_right_handed():
    from orientlab import plot

    ax = plot.new_axes(ned=True)
    assert ax.zaxis_inverted() and ax.yaxis_inverted() and not ax.xaxis_inverted()
    assert "down" in ax.get_zlabel()
    plain = plot.new_axes()
    assert not plain.zaxis_inverted()


def test_alt_text_says_the_view():
    (ax,) = plot.draw_frames([ol.rot_z(np.radians(30))], labels=["b"])
    assert f"seen from elevation {ax.elev:.0f}°, azimuth {ax.azim:.0f}°" in plot.alt_text(ax.figure)


def _overlaps(ax):
    boxes = label_boxes(ax)
    return [(a, b) for i, (a, box_a) in enumerate(boxes) for b, box_b in boxes[i + 1:]
            if box_a.overlaps(box_b)]


# The labels and arrows of the roll-pitch-yaw picture at 48 combinations and of every notebook
# figure: tests/test_figures.py, on the figures as the explorer and the notebooks draw them.


def test_point_label_does_not_sit_on_a_frame_label():
    """Notebook 03: p at x^a = (0, 1, 0) between frame a and frame b = Rz(90) a."""
    ax = plot.draw_frame(np.eye(3), label="a", reference=True)
    plot.draw_frame(ol.rot_z(np.pi / 2), ax, label="b")
    plot.draw_point([0.0, 1.0, 0.0], ax, label="p")
    assert _overlaps(ax) == []


def test_alt_text_says_what_is_drawn_with_its_numbers():
    ax = plot.new_axes(title="two frames")
    plot.draw_frame(np.eye(3), ax, label="w")
    plot.draw_frame(ol.rot_z(np.pi / 2), ax, label="b")
    plot.draw_point([1.0, 0, 0], ax, label="p")
    text = plot.alt_text(ax.figure)
    assert "'two frames'" in text
    assert "frame b: x_b points to (0.00, 1.00, 0.00), y_b points to (-1.00, 0.00, 0.00)" in text
    assert "point p at (1.00, 0.00, 0.00)" in text
    assert "$" not in text


def test_alt_text_of_an_ordinary_plot_names_its_axes_and_lines():
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="float64")
    ax.set_xlabel("n")
    ax.set_ylabel("error")
    ax.set_title("drift")
    assert plot.alt_text(fig) == "picture 'drift': plot of error against n; lines: float64."


def test_figure_bundle_carries_the_png_and_an_img_with_the_alt_text():
    import base64

    ax = plot.draw_frame(ol.rot_x(0.3), label="b")
    bundle = plot.figure_bundle(ax.figure)
    assert base64.b64decode(bundle["image/png"]).startswith(b"\x89PNG")
    assert bundle["text/plain"] == plot.alt_text(ax.figure)
    assert 'alt="picture: frame b: x_b points to' in bundle["text/html"]
    assert bundle["image/png"] in bundle["text/html"]


def test_rpy_explorer_run_headless_leaves_a_picture_and_its_sliders_state(tmp_path):
    """Under nbclient (as nbval and the grader run notebooks) the explorer's output is an image
    with alt text, not only `interactive(children=...)` text, and the sliders' state is saved."""
    import html
    import re

    import nbclient
    import nbformat

    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("from orientlab.notebook import *"),
        nbformat.v4.new_code_cell("plot.rpy_explorer(roll=20, pitch=10, yaw=45)")])
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3", resources={
        "metadata": {"path": str(tmp_path)}}).execute()
    outputs = nb.cells[1].outputs
    pictures = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(pictures) == 1
    alt = html.unescape(re.search(r'alt="([^"]*)"', pictures[0].data["text/html"]).group(1))
    assert alt.startswith("picture 'roll 20, pitch 10, yaw 45 deg': axes north, east, down")
    sliders = [o for o in outputs if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
    assert len(sliders) == 1
    state = nb.metadata.widgets["application/vnd.jupyter.widget-state+json"]["state"]
    assert sliders[0].data["application/vnd.jupyter.widget-view+json"]["model_id"] in state
