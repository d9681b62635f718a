"""Every tolerance and threshold the checker judges with, named once (the output kinds that use
them: :mod:`orientlab.checker.kinds`; why each value: docs/checker.md).

Numbers only and nothing imported: :mod:`orientlab.checker.coerce` reads :data:`IMAG_TOL` in a
grading kernel too, where this source runs before it
(:func:`orientlab.grading.kernel.kernel_sources`).
"""

# --- how close an answer must be to the reference -------------------------------------------
#: Tolerance of computed results (function answers).
COMPUTED = 1e-8
#: Tolerance of values a student types by hand: eight typed digits are right.
TYPED = 1e-6
#: Tolerance of computed results at inputs near a singularity of the map the answer computes
#: (pitch near +-90 degrees for roll-pitch-yaw, an angle near 0 or pi for the axis-angle of a
#: matrix): a correct double-precision method loses up to about sqrt(eps) = 1.5e-8 there (the
#: textbook arcsin / arccos formulas; SciPy's as_euler, which snaps to the lock within 1e-7,
#: loses 2e-7). Probes tagged "near singular" (exercises.base.NEAR_SINGULAR) are judged with it.
CONDITIONED = 1e-6
#: Results looser than their tolerance but within this are "right to low precision" (float32 or
#: rounding); off only on hidden grading inputs and within this, an answer keeps its points and is
#: flagged for review.
LOW_PRECISION = 1e-4
#: Agreement a sympy answer needs at every sample point (relative to the entry's size); its values
#: there are also judged orthonormal to it.
SAMPLE_TOL = 1e-9

# --- what a matrix, a vector or a number is --------------------------------------------------
#: A matrix M is orthonormal when every entry of M^T M - 1 is within this (a rotation when its det
#: is +1); two rotations this close are the same one.  (``orientlab.is_rotation_matrix``'s
#: default ``atol`` is the same number.)
ORTHONORMAL = 1e-6
#: A vector or quaternion is a unit one when its norm is within this of 1.
UNIT = 1e-6
#: Two outputs whose entries differ by at most this are the same numbers (the student's output and
#: the one a misconception gives, for a diagnosis).
SAME_NUMBERS = 1e-9
#: A complex number whose imaginary part is this small (relative) is read as a real number
#: (Rodrigues by an eigendecomposition returns complex arrays with zero imaginary part).
IMAG_TOL = 1e-9
