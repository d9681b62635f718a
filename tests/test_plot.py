import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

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
    (ax,) = plot.draw_frames([np.eye(3), ol.rot_x(1.0)], overlay=True)
    assert len(ax.collections) == 6


def test_draw_point_and_image():
    ax = plot.draw_point([1.0, 0, 0], label="x", image=[0, 1.0, 0])
    assert len(ax.collections) == 2 and len(ax.lines) == 1
    path = np.array(ax.lines[0].get_data_3d())
    assert np.allclose(np.linalg.norm(path, axis=0), 1.0)  # the arc stays on the unit sphere


def test_draw_rotation_axis_title_has_the_angle():
    ax = plot.draw_rotation_axis(ol.matrix_from_axis_angle([0, 0, 1], np.pi / 3))
    assert "60.0 deg" in ax.get_title()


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
