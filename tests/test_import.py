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


def _fresh(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)


def test_the_checker_imports_first_in_a_fresh_interpreter():
    out = _fresh("import orientlab.checker as c, orientlab; "
                 "print(c.check('principal.rot_x', ...).status, orientlab.project_to_so3.__name__)")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["not-attempted", "project_to_so3"]


def test_import_orientlab_works_whatever_the_order_of_its_imports():
    """The checker imports the modules it uses, not the package: with orientlab/__init__.py's
    checker import moved first (before every numeric function is bound), the package still loads
    and checks (an import cycle held by the order of the lines would fail here)."""
    code = """if True:
    import importlib.util, pathlib, sys
    import orientlab as installed
    path = pathlib.Path(installed.__file__)
    for name in [m for m in sys.modules if m == "orientlab" or m.startswith("orientlab.")]:
        del sys.modules[name]
    line = "from .checker import Result, check, exercises"
    src = path.read_text()
    assert line in src
    src = line + "\\n" + src.replace(line, "")
    spec = importlib.util.spec_from_file_location("orientlab", path,
                                                  submodule_search_locations=[str(path.parent)])
    module = importlib.util.module_from_spec(spec)
    sys.modules["orientlab"] = module
    exec(compile(src, str(path), "exec"), module.__dict__)
    print(module.check("composition.compose", lambda A, B: A @ B).status)
"""
    out = _fresh(code)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "correct"


def test_the_file_readers_live_in_files_and_are_still_importable_from_kernel():
    """grading/files.py holds the safe file readers; scripts that import them from grading/kernel.py
    (their old home) get the same objects."""
    from orientlab.grading import files, kernel

    for name in ("MAX_COPIED_FILE", "SCRATCH_PREFIX", "copy_data_files", "read_regular",
                 "remove_stale_scratch", "remove_tree"):
        assert getattr(kernel, name) is getattr(files, name), name
    assert files.read_regular.__module__ == "orientlab.grading.files"
