"""Notebook 02 (principal rotations): R_x, R_y and R_z as sympy matrices."""

from __future__ import annotations

from .base import RADIANS_AGAIN, SINES_SWAPPED, Diagnosis, Exercise, in_degrees


def _principal(axis):
    def build():
        from orientlab import symbolic as S
        return S.principal_rotation(axis)
    return build


def _sine_signs(a):
    """Where R_a's two sines sit: column of e_next has +sin θ in the row of e_after, column of
    e_after has -sin θ in the row of e_next (next, after: the axes after ``a`` in cyclic order)."""
    i = "xyz".index(a)
    n, m = (i + 1) % 3, (i + 2) % 3
    return (f"For a small θ > 0, e_{'xyz'[n]} tips towards +e_{'xyz'[m]}: column {n + 1} has +sin θ "
            f"in row {m + 1}, and column {m + 1} has -sin θ in row {n + 1}. Swap the signs of your "
            "two sines.")


def _exercise(a):
    return Exercise(
        id=f"principal.rot_{a}", notebook="02-principal-rotations", variable=f"R_{a}", points=1,
        kind="sympy", expects=f"a 3x3 sympy Matrix in the symbol θ (S.theta): R_{a}(θ)",
        reference=_principal(a), symbols=("theta",), section=f"R_{a}",
        reference_calls=(f"S.rot_{a}", "S.principal_rotation"),
        diagnoses=(
            Diagnosis("transpose",
                      "The signs of the sines are swapped: this is the transpose, R^T = "
                      f"R_{a}(-θ), the rotation the other way (R_ba instead of R_ab). "
                      "Column j must be where basis vector j goes.",
                      variant=lambda: _principal(a)().T, label=SINES_SWAPPED,
                      hint=f"Rotate e_{'xyz'[('xyz'.index(a) + 1) % 3]} by a small positive θ: "
                           "which way does it move? That image is its column.",
                      stronger_hint=_sine_signs(a)),
            Diagnosis("degrees",
                      "This is the rotation by θ degrees: θ is an angle in radians already (sympy's "
                      "sin and cos take radians), so write sin(θ) and cos(θ), with no pi/180 "
                      "(sp.rad) inside.",
                      variant=lambda: in_degrees(_principal(a)(), ("theta",)), label=RADIANS_AGAIN,
                      hint="S.theta is in radians: sp.cos(S.theta) is already right.",
                      stronger_hint="Remove every pi/180 and sp.rad(...) from your matrix: write "
                                    "sp.cos(S.theta) and sp.sin(S.theta) as they are."),
            *[Diagnosis("wrong axis",
                        f"This is the rotation about the {b} axis, not the {a} axis: the {a} axis "
                        f"must stay fixed, so column {'xyz'.index(a) + 1} is e_{a}.",
                        variant=lambda b=b: _principal(b)(), label="rotation about the wrong axis",
                        hint=f"Which basis vector does a rotation about the {a} axis leave alone?",
                        stronger_hint=f"The {a} axis stays fixed: row {'xyz'.index(a) + 1} and column "
                                      f"{'xyz'.index(a) + 1} are those of the identity (1 on the "
                                      "diagonal, 0 beside it), and cos θ and sin θ fill the other "
                                      "four entries.")
              for b in "xyz" if b != a],
        ),
        hints=("Write where e_x, e_y and e_z go when rotated by θ about the "
               f"{a} axis; those images are the columns.",
               f"Only the plane perpendicular to the {a} axis turns: in it, a vector at "
               "angle 0 goes to (cos θ, sin θ) in the next two axes (in cyclic order)."),
    )


EXERCISES = [_exercise(a) for a in "xyz"]
