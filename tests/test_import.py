import subprocess
import sys


def test_import_is_light():
    code = ("import sys, orientlab; "
            "heavy = [m for m in ('sympy', 'matplotlib', 'scipy') if m in sys.modules]; "
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"import orientlab loaded {out.stdout.strip()}"


def test_public_api_matches_design():
    import orientlab

    design_names = """rot_x rot_y rot_z hat vee is_rotation_matrix project_to_so3 angle_between
    random_rotations matrix_from_euler euler_from_matrix matrix_from_rpy rpy_from_matrix
    distance_to_gimbal_lock matrix_from_axis_angle axis_angle_from_matrix quat_multiply
    quat_conjugate quat_inverse quat_norm quat_normalize matrix_from_quat quat_from_matrix
    quat_from_axis_angle axis_angle_from_quat quat_rotate quat_to_xyzw quat_from_xyzw""".split()
    missing = [n for n in design_names if not callable(getattr(orientlab, n, None))]
    assert not missing
