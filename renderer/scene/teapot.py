"""Martin Newell's Utah teapot as bicubic Bezier patches, tessellated with numpy.

The control data is the classic public 306-vertex / 32-patch set (rim, body,
handle, spout, lid, bottom) that glutSolidTeapot and countless "teaset" data
files use.  It was transcribed from Mark Kilgard's ``opengl4_examples``
(``tessellation/teapot.cpp``, itself adapted from Steve Baker's
``teaset.tgz``), where the patch indices are 0-based, exactly as below.

Conventions
-----------
* ``teapot_patches()`` returns the control points in Newell's original frame:
  z up, base at z = 0, top of the lid knob at z = 3.15, spout toward +x,
  handle toward -x.
* Within a patch's 16 indices, ``index % 4`` runs along the patch parameter
  ``u`` and ``index // 4`` along ``v`` (this is how freeglut feeds the data to
  ``glMap2f``: u-stride 3, v-stride 12), so ``patches[p, i, j]`` is the control
  point for ``v``-row ``i`` and ``u``-column ``j``.
* ``tessellate_teapot(size)`` places the result exactly as freeglut's
  ``glutSolidTeapot(size)`` does::

      p_out = Rx(270 deg) * S(0.5 * size) * T(0, 0, -1.5) * p_newell

  i.e. ``(x, y, z)_out = 0.5 * size * (x, z - 1.5, -y)_newell``: y up, spout
  toward +x, y spanning [-0.75, 0.825] * size.
"""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentError

__all__ = ["teapot_patches", "tessellate_teapot", "tessellate_patches", "patch_surface", "tessellate_as_gpu",
           "newell_to_glut", "TEAPOT_VERTICES", "TEAPOT_PATCH_INDICES"]

# fmt: off
# The 306 control vertices of Newell's teapot (x, y, z), four per line.
_VERTEX_DATA = (
    1.4, 0.0, 2.4,  1.4, -0.784, 2.4,  0.784, -1.4, 2.4,  0.0, -1.4, 2.4,                               # 0
    1.3375, 0.0, 2.53125,  1.3375, -0.749, 2.53125,  0.749, -1.3375, 2.53125,  0.0, -1.3375, 2.53125,   # 4
    1.4375, 0.0, 2.53125,  1.4375, -0.805, 2.53125,  0.805, -1.4375, 2.53125,  0.0, -1.4375, 2.53125,   # 8
    1.5, 0.0, 2.4,  1.5, -0.84, 2.4,  0.84, -1.5, 2.4,  0.0, -1.5, 2.4,                                 # 12
    -0.784, -1.4, 2.4,  -1.4, -0.784, 2.4,  -1.4, 0.0, 2.4,  -0.749, -1.3375, 2.53125,                  # 16
    -1.3375, -0.749, 2.53125,  -1.3375, 0.0, 2.53125,  -0.805, -1.4375, 2.53125,  -1.4375, -0.805, 2.53125,  # 20
    -1.4375, 0.0, 2.53125,  -0.84, -1.5, 2.4,  -1.5, -0.84, 2.4,  -1.5, 0.0, 2.4,                       # 24
    -1.4, 0.784, 2.4,  -0.784, 1.4, 2.4,  0.0, 1.4, 2.4,  -1.3375, 0.749, 2.53125,                      # 28
    -0.749, 1.3375, 2.53125,  0.0, 1.3375, 2.53125,  -1.4375, 0.805, 2.53125,  -0.805, 1.4375, 2.53125,  # 32
    0.0, 1.4375, 2.53125,  -1.5, 0.84, 2.4,  -0.84, 1.5, 2.4,  0.0, 1.5, 2.4,                           # 36
    0.784, 1.4, 2.4,  1.4, 0.784, 2.4,  0.749, 1.3375, 2.53125,  1.3375, 0.749, 2.53125,                # 40
    0.805, 1.4375, 2.53125,  1.4375, 0.805, 2.53125,  0.84, 1.5, 2.4,  1.5, 0.84, 2.4,                  # 44
    1.75, 0.0, 1.875,  1.75, -0.98, 1.875,  0.98, -1.75, 1.875,  0.0, -1.75, 1.875,                     # 48
    2.0, 0.0, 1.35,  2.0, -1.12, 1.35,  1.12, -2.0, 1.35,  0.0, -2.0, 1.35,                             # 52
    2.0, 0.0, 0.9,  2.0, -1.12, 0.9,  1.12, -2.0, 0.9,  0.0, -2.0, 0.9,                                 # 56
    -0.98, -1.75, 1.875,  -1.75, -0.98, 1.875,  -1.75, 0.0, 1.875,  -1.12, -2.0, 1.35,                  # 60
    -2.0, -1.12, 1.35,  -2.0, 0.0, 1.35,  -1.12, -2.0, 0.9,  -2.0, -1.12, 0.9,                          # 64
    -2.0, 0.0, 0.9,  -1.75, 0.98, 1.875,  -0.98, 1.75, 1.875,  0.0, 1.75, 1.875,                        # 68
    -2.0, 1.12, 1.35,  -1.12, 2.0, 1.35,  0.0, 2.0, 1.35,  -2.0, 1.12, 0.9,                             # 72
    -1.12, 2.0, 0.9,  0.0, 2.0, 0.9,  0.98, 1.75, 1.875,  1.75, 0.98, 1.875,                            # 76
    1.12, 2.0, 1.35,  2.0, 1.12, 1.35,  1.12, 2.0, 0.9,  2.0, 1.12, 0.9,                                # 80
    2.0, 0.0, 0.45,  2.0, -1.12, 0.45,  1.12, -2.0, 0.45,  0.0, -2.0, 0.45,                             # 84
    1.5, 0.0, 0.225,  1.5, -0.84, 0.225,  0.84, -1.5, 0.225,  0.0, -1.5, 0.225,                         # 88
    1.5, 0.0, 0.15,  1.5, -0.84, 0.15,  0.84, -1.5, 0.15,  0.0, -1.5, 0.15,                             # 92
    -1.12, -2.0, 0.45,  -2.0, -1.12, 0.45,  -2.0, 0.0, 0.45,  -0.84, -1.5, 0.225,                       # 96
    -1.5, -0.84, 0.225,  -1.5, 0.0, 0.225,  -0.84, -1.5, 0.15,  -1.5, -0.84, 0.15,                      # 100
    -1.5, 0.0, 0.15,  -2.0, 1.12, 0.45,  -1.12, 2.0, 0.45,  0.0, 2.0, 0.45,                             # 104
    -1.5, 0.84, 0.225,  -0.84, 1.5, 0.225,  0.0, 1.5, 0.225,  -1.5, 0.84, 0.15,                         # 108
    -0.84, 1.5, 0.15,  0.0, 1.5, 0.15,  1.12, 2.0, 0.45,  2.0, 1.12, 0.45,                              # 112
    0.84, 1.5, 0.225,  1.5, 0.84, 0.225,  0.84, 1.5, 0.15,  1.5, 0.84, 0.15,                            # 116
    -1.6, 0.0, 2.025,  -1.6, -0.3, 2.025,  -1.5, -0.3, 2.25,  -1.5, 0.0, 2.25,                          # 120
    -2.3, 0.0, 2.025,  -2.3, -0.3, 2.025,  -2.5, -0.3, 2.25,  -2.5, 0.0, 2.25,                          # 124
    -2.7, 0.0, 2.025,  -2.7, -0.3, 2.025,  -3.0, -0.3, 2.25,  -3.0, 0.0, 2.25,                          # 128
    -2.7, 0.0, 1.8,  -2.7, -0.3, 1.8,  -3.0, -0.3, 1.8,  -3.0, 0.0, 1.8,                                # 132
    -1.5, 0.3, 2.25,  -1.6, 0.3, 2.025,  -2.5, 0.3, 2.25,  -2.3, 0.3, 2.025,                            # 136
    -3.0, 0.3, 2.25,  -2.7, 0.3, 2.025,  -3.0, 0.3, 1.8,  -2.7, 0.3, 1.8,                               # 140
    -2.7, 0.0, 1.575,  -2.7, -0.3, 1.575,  -3.0, -0.3, 1.35,  -3.0, 0.0, 1.35,                          # 144
    -2.5, 0.0, 1.125,  -2.5, -0.3, 1.125,  -2.65, -0.3, 0.9375,  -2.65, 0.0, 0.9375,                    # 148
    -2.0, -0.3, 0.9,  -1.9, -0.3, 0.6,  -1.9, 0.0, 0.6,  -3.0, 0.3, 1.35,                               # 152
    -2.7, 0.3, 1.575,  -2.65, 0.3, 0.9375,  -2.5, 0.3, 1.125,  -1.9, 0.3, 0.6,                          # 156
    -2.0, 0.3, 0.9,  1.7, 0.0, 1.425,  1.7, -0.66, 1.425,  1.7, -0.66, 0.6,                             # 160
    1.7, 0.0, 0.6,  2.6, 0.0, 1.425,  2.6, -0.66, 1.425,  3.1, -0.66, 0.825,                            # 164
    3.1, 0.0, 0.825,  2.3, 0.0, 2.1,  2.3, -0.25, 2.1,  2.4, -0.25, 2.025,                              # 168
    2.4, 0.0, 2.025,  2.7, 0.0, 2.4,  2.7, -0.25, 2.4,  3.3, -0.25, 2.4,                                # 172
    3.3, 0.0, 2.4,  1.7, 0.66, 0.6,  1.7, 0.66, 1.425,  3.1, 0.66, 0.825,                               # 176
    2.6, 0.66, 1.425,  2.4, 0.25, 2.025,  2.3, 0.25, 2.1,  3.3, 0.25, 2.4,                              # 180
    2.7, 0.25, 2.4,  2.8, 0.0, 2.475,  2.8, -0.25, 2.475,  3.525, -0.25, 2.49375,                       # 184
    3.525, 0.0, 2.49375,  2.9, 0.0, 2.475,  2.9, -0.15, 2.475,  3.45, -0.15, 2.5125,                    # 188
    3.45, 0.0, 2.5125,  2.8, 0.0, 2.4,  2.8, -0.15, 2.4,  3.2, -0.15, 2.4,                              # 192
    3.2, 0.0, 2.4,  3.525, 0.25, 2.49375,  2.8, 0.25, 2.475,  3.45, 0.15, 2.5125,                       # 196
    2.9, 0.15, 2.475,  3.2, 0.15, 2.4,  2.8, 0.15, 2.4,  0.0, 0.0, 3.15,                                # 200
    0.0, -0.002, 3.15,  0.002, 0.0, 3.15,  0.8, 0.0, 3.15,  0.8, -0.45, 3.15,                           # 204
    0.45, -0.8, 3.15,  0.0, -0.8, 3.15,  0.0, 0.0, 2.85,  0.2, 0.0, 2.7,                                # 208
    0.2, -0.112, 2.7,  0.112, -0.2, 2.7,  0.0, -0.2, 2.7,  -0.002, 0.0, 3.15,                           # 212
    -0.45, -0.8, 3.15,  -0.8, -0.45, 3.15,  -0.8, 0.0, 3.15,  -0.112, -0.2, 2.7,                        # 216
    -0.2, -0.112, 2.7,  -0.2, 0.0, 2.7,  0.0, 0.002, 3.15,  -0.8, 0.45, 3.15,                           # 220
    -0.45, 0.8, 3.15,  0.0, 0.8, 3.15,  -0.2, 0.112, 2.7,  -0.112, 0.2, 2.7,                            # 224
    0.0, 0.2, 2.7,  0.45, 0.8, 3.15,  0.8, 0.45, 3.15,  0.112, 0.2, 2.7,                                # 228
    0.2, 0.112, 2.7,  0.4, 0.0, 2.55,  0.4, -0.224, 2.55,  0.224, -0.4, 2.55,                           # 232
    0.0, -0.4, 2.55,  1.3, 0.0, 2.55,  1.3, -0.728, 2.55,  0.728, -1.3, 2.55,                           # 236
    0.0, -1.3, 2.55,  1.3, 0.0, 2.4,  1.3, -0.728, 2.4,  0.728, -1.3, 2.4,                              # 240
    0.0, -1.3, 2.4,  -0.224, -0.4, 2.55,  -0.4, -0.224, 2.55,  -0.4, 0.0, 2.55,                         # 244
    -0.728, -1.3, 2.55,  -1.3, -0.728, 2.55,  -1.3, 0.0, 2.55,  -0.728, -1.3, 2.4,                      # 248
    -1.3, -0.728, 2.4,  -1.3, 0.0, 2.4,  -0.4, 0.224, 2.55,  -0.224, 0.4, 2.55,                         # 252
    0.0, 0.4, 2.55,  -1.3, 0.728, 2.55,  -0.728, 1.3, 2.55,  0.0, 1.3, 2.55,                            # 256
    -1.3, 0.728, 2.4,  -0.728, 1.3, 2.4,  0.0, 1.3, 2.4,  0.224, 0.4, 2.55,                             # 260
    0.4, 0.224, 2.55,  0.728, 1.3, 2.55,  1.3, 0.728, 2.55,  0.728, 1.3, 2.4,                           # 264
    1.3, 0.728, 2.4,  0.0, 0.0, 0.0,  1.5, 0.0, 0.15,  1.5, 0.84, 0.15,                                 # 268
    0.84, 1.5, 0.15,  0.0, 1.5, 0.15,  1.5, 0.0, 0.075,  1.5, 0.84, 0.075,                              # 272
    0.84, 1.5, 0.075,  0.0, 1.5, 0.075,  1.425, 0.0, 0.0,  1.425, 0.798, 0.0,                           # 276
    0.798, 1.425, 0.0,  0.0, 1.425, 0.0,  -0.84, 1.5, 0.15,  -1.5, 0.84, 0.15,                          # 280
    -1.5, 0.0, 0.15,  -0.84, 1.5, 0.075,  -1.5, 0.84, 0.075,  -1.5, 0.0, 0.075,                         # 284
    -0.798, 1.425, 0.0,  -1.425, 0.798, 0.0,  -1.425, 0.0, 0.0,  -1.5, -0.84, 0.15,                     # 288
    -0.84, -1.5, 0.15,  0.0, -1.5, 0.15,  -1.5, -0.84, 0.075,  -0.84, -1.5, 0.075,                      # 292
    0.0, -1.5, 0.075,  -1.425, -0.798, 0.0,  -0.798, -1.425, 0.0,  0.0, -1.425, 0.0,                    # 296
    0.84, -1.5, 0.15,  1.5, -0.84, 0.15,  0.84, -1.5, 0.075,  1.5, -0.84, 0.075,                        # 300
    0.798, -1.425, 0.0,  1.425, -0.798, 0.0,                                                            # 304
)

# The 32 patches: 16 zero-based indices into the vertex list each, row-major
# (index % 4 -> u, index // 4 -> v).
_PATCH_DATA = (
    (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),                                   # rim
    (3, 16, 17, 18, 7, 19, 20, 21, 11, 22, 23, 24, 15, 25, 26, 27),
    (18, 28, 29, 30, 21, 31, 32, 33, 24, 34, 35, 36, 27, 37, 38, 39),
    (30, 40, 41, 0, 33, 42, 43, 4, 36, 44, 45, 8, 39, 46, 47, 12),
    (12, 13, 14, 15, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59),                         # upper body
    (15, 25, 26, 27, 51, 60, 61, 62, 55, 63, 64, 65, 59, 66, 67, 68),
    (27, 37, 38, 39, 62, 69, 70, 71, 65, 72, 73, 74, 68, 75, 76, 77),
    (39, 46, 47, 12, 71, 78, 79, 48, 74, 80, 81, 52, 77, 82, 83, 56),
    (56, 57, 58, 59, 84, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95),                         # lower body
    (59, 66, 67, 68, 87, 96, 97, 98, 91, 99, 100, 101, 95, 102, 103, 104),
    (68, 75, 76, 77, 98, 105, 106, 107, 101, 108, 109, 110, 104, 111, 112, 113),
    (77, 82, 83, 56, 107, 114, 115, 84, 110, 116, 117, 88, 113, 118, 119, 92),
    (120, 121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131, 132, 133, 134, 135),         # handle
    (123, 136, 137, 120, 127, 138, 139, 124, 131, 140, 141, 128, 135, 142, 143, 132),
    (132, 133, 134, 135, 144, 145, 146, 147, 148, 149, 150, 151, 68, 152, 153, 154),
    (135, 142, 143, 132, 147, 155, 156, 144, 151, 157, 158, 148, 154, 159, 160, 68),
    (161, 162, 163, 164, 165, 166, 167, 168, 169, 170, 171, 172, 173, 174, 175, 176),         # spout
    (164, 177, 178, 161, 168, 179, 180, 165, 172, 181, 182, 169, 176, 183, 184, 173),
    (173, 174, 175, 176, 185, 186, 187, 188, 189, 190, 191, 192, 193, 194, 195, 196),         # spout tip
    (176, 183, 184, 173, 188, 197, 198, 185, 192, 199, 200, 189, 196, 201, 202, 193),
    (203, 203, 203, 203, 206, 207, 208, 209, 210, 210, 210, 210, 211, 212, 213, 214),         # lid knob
    (203, 203, 203, 203, 209, 216, 217, 218, 210, 210, 210, 210, 214, 219, 220, 221),
    (203, 203, 203, 203, 218, 223, 224, 225, 210, 210, 210, 210, 221, 226, 227, 228),
    (203, 203, 203, 203, 225, 229, 230, 206, 210, 210, 210, 210, 228, 231, 232, 211),
    (211, 212, 213, 214, 233, 234, 235, 236, 237, 238, 239, 240, 241, 242, 243, 244),         # lid
    (214, 219, 220, 221, 236, 245, 246, 247, 240, 248, 249, 250, 244, 251, 252, 253),
    (221, 226, 227, 228, 247, 254, 255, 256, 250, 257, 258, 259, 253, 260, 261, 262),
    (228, 231, 232, 211, 256, 263, 264, 233, 259, 265, 266, 237, 262, 267, 268, 241),
    (269, 269, 269, 269, 278, 279, 280, 281, 274, 275, 276, 277, 270, 271, 272, 273),         # bottom
    (269, 269, 269, 269, 281, 288, 289, 290, 277, 285, 286, 287, 273, 282, 283, 284),
    (269, 269, 269, 269, 290, 297, 298, 299, 287, 294, 295, 296, 284, 291, 292, 293),
    (269, 269, 269, 269, 299, 304, 305, 278, 296, 302, 303, 274, 293, 300, 301, 270),
)
# fmt: on

#: (306, 3) float64 control vertices in Newell's frame (read-only).
TEAPOT_VERTICES = np.array(_VERTEX_DATA, dtype=np.float64).reshape(-1, 3)
TEAPOT_VERTICES.flags.writeable = False
#: (32, 16) zero-based patch indices (read-only).
TEAPOT_PATCH_INDICES = np.array(_PATCH_DATA, dtype=np.int64)
TEAPOT_PATCH_INDICES.flags.writeable = False

# Orientation: with u = index % 4 and v = index // 4, dP/du x dP/dv points out
# of the teapot on all 32 patches of this data set (checked: normals agree
# across every shared patch edge, point away from the handle/spout tube axes,
# +z at the lid pole, -z at the bottom pole), so no patch needs flipping.


def teapot_patches() -> np.ndarray:
    """Control points of the 32 bicubic patches, shape (32, 4, 4, 3) float64.

    ``result[p, i, j]`` is the control point of patch ``p`` in v-row ``i`` and
    u-column ``j``, in Newell's frame (z up, base at z = 0, top at z = 3.15).
    A fresh copy is returned on every call.
    """
    return TEAPOT_VERTICES[TEAPOT_PATCH_INDICES].reshape(32, 4, 4, 3).copy()


def _bernstein(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Bernstein basis and its derivative at parameters t: two (len(t), 4) arrays."""
    s = 1.0 - t
    b = np.stack([s**3, 3.0 * t * s**2, 3.0 * t**2 * s, t**3], axis=-1)
    db = np.stack([-3.0 * s**2, 3.0 * s**2 - 6.0 * t * s, 6.0 * t * s - 3.0 * t**2, 3.0 * t**2], axis=-1)
    return b, db


def _eval_derivs(cp: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Partial derivatives at matched parameter arrays.

    cp: (K, 4, 4, 3) control points (one patch per sample), u, v: (K,).
    Returns dP/du and dP/dv, both (K, 3).
    """
    bu, dbu = _bernstein(u)
    bv, dbv = _bernstein(v)
    du = np.einsum("ki,kj,kijc->kc", bv, dbu, cp)
    dv = np.einsum("ki,kj,kijc->kc", dbv, bu, cp)
    return du, dv


def _newell_surface(grid: int):
    """Evaluate all teapot patches on the lattice in Newell's frame (see
    :func:`patch_surface`); points on the axis of revolution get the exact axis
    direction as their normal."""
    return patch_surface(teapot_patches(), grid, axis_poles=True)


def patch_surface(cp: np.ndarray, grid: int, axis_poles: bool = False):
    """Evaluate bicubic patches on the lattice of their parameters.

    ``cp``: (P, 4, 4, 3) control points, ``[patch, v-row, u-column]``. Returns (t,
    pos, nrm) with t the (grid+1,) parameter values, pos (P, G, G, 3) and unit
    normals dP/du x dP/dv, nrm (P, G, G, 3), indexed [patch, v-row, u-column].
    Where that cross product vanishes (a patch edge collapsed to a point, as at the
    teapot's poles) the derivatives are taken a little inside the patch; with
    ``axis_poles``, such points on the z axis get the exact axis direction.
    """
    cp = np.asarray(cp, dtype=np.float64)
    n = grid + 1
    t = np.linspace(0.0, 1.0, n)
    b, db = _bernstein(t)
    # S[p, a, b] = sum_ij Bv[a, i] Bu[b, j] P[p, i, j]
    pos = np.einsum("ai,bj,pijc->pabc", b, b, cp)
    du = np.einsum("ai,bj,pijc->pabc", b, db, cp)
    dv = np.einsum("ai,bj,pijc->pabc", db, b, cp)
    nrm = np.cross(du, dv)
    length = np.linalg.norm(nrm, axis=-1)
    scale = np.linalg.norm(du, axis=-1) * np.linalg.norm(dv, axis=-1)
    bad = length <= 1e-9 * np.maximum(scale, 1.0)

    if np.any(bad):
        # A derivative vanishes here (patch poles of the lid and bottom).
        # Re-evaluate the derivatives a little inside the patch; the limit
        # normal of these smooth poles is what we get up to O(h).
        p_idx, a_idx, b_idx = np.nonzero(bad)
        h = 1e-4
        uu = t[b_idx]
        vv = t[a_idx]
        uu = np.where(uu < 0.5, uu + h, uu - h)
        vv = np.where(vv < 0.5, vv + h, vv - h)
        du2, dv2 = _eval_derivs(cp[p_idx], uu, vv)
        fixed = np.cross(du2, dv2)
        if axis_poles:
            # Points on the axis of revolution: snap to the exact axis direction.
            on_axis = np.all(np.abs(pos[p_idx, a_idx, b_idx, :2]) < 1e-9, axis=-1)
            axis_dir = np.zeros_like(fixed)
            axis_dir[:, 2] = np.where(fixed[:, 2] >= 0.0, 1.0, -1.0)
            fixed = np.where(on_axis[:, None], axis_dir, fixed)
        nrm[p_idx, a_idx, b_idx] = fixed
        length = np.linalg.norm(nrm, axis=-1)

    nrm = nrm / np.maximum(length, 1e-300)[..., None]
    return t, pos, nrm


def tessellate_patches(cp: np.ndarray, grid: int = 10, axis_poles: bool = False):
    """Triangulate bicubic patches ``cp`` (P, 4, 4, 3) on a (grid+1)^2 lattice of
    their parameters each: ``(positions, normals, texcoords, indices)`` as
    :func:`tessellate_teapot` returns them (positions and normals in float64), in
    the control points' own frame."""
    grid = int(grid)
    if grid < 1:
        raise ArgumentError(f"grid must be >= 1, got {grid!r}")
    t, pos, nrm = patch_surface(cp, grid, axis_poles)
    count = len(pos)
    n = grid + 1
    per_patch = n * n

    # Texcoords: (u, v) = (column parameter, row parameter).
    uu, vv = np.meshgrid(t, t, indexing="xy")  # uu[a, b] = t[b], vv[a, b] = t[a]
    uv = np.stack([uu, vv], axis=-1).reshape(1, per_patch, 2)
    texcoords = np.broadcast_to(uv, (count, per_patch, 2)).reshape(-1, 2)

    # Two triangles per lattice quad; (v00, v01, v11) has face normal ~ du x dv.
    a, b = np.meshgrid(np.arange(grid), np.arange(grid), indexing="ij")
    v00 = (a * n + b).ravel()
    v01 = v00 + 1
    v10 = v00 + n
    v11 = v10 + 1
    quad_tris = np.concatenate(
        [np.stack([v00, v01, v11], axis=-1), np.stack([v00, v11, v10], axis=-1)]
    )
    tris = []
    flat_pos = pos.reshape(count, per_patch, 3)
    for p in range(count):
        pa, pb, pc = (flat_pos[p][quad_tris[:, k]] for k in range(3))
        area2 = np.linalg.norm(np.cross(pb - pa, pc - pa), axis=-1)
        tris.append(quad_tris[area2 > 1e-12] + p * per_patch)
    indices = np.concatenate(tris).astype(np.uint32)
    return pos.reshape(-1, 3), nrm.reshape(-1, 3), np.ascontiguousarray(texcoords, dtype=np.float32), indices


def tessellate_as_gpu(cp: np.ndarray, level: int):
    """Bicubic patches ``cp`` (P, 4, 4, 3) (``[patch, v-row, u-column]``) as the GPU
    tessellates them at a fixed ``level`` (``shaders/bezier.tesc`` and ``.tese``:
    GL's quad domain with equal spacing, a (level + 1)^2 lattice of (u, v) = (i /
    level, j / level)), with positions and normals computed as ``bezier.tese``
    computes them: the normal dP/du x dP/dv, taken at (u +- h, v +- h) toward the
    patch's inside, h = 1e-3, where it is shorter than 1e-4 |dP/du| |dP/dv| or one
    derivative is below 1e-5 of the other (collapsed edges). Returns ``(positions,
    normals, texcoords, triangles)``: (N, 3) float64, unit (N, 3) float64, (N, 2)
    the (u, v) of each point, (M, 3) indices, two triangles a lattice quad wound as
    du x dv (zero-area ones at collapsed edges dropped); the diagonal of each quad
    is one of the two GL may choose."""
    cp = np.asarray(cp, dtype=np.float64)
    level = int(level)
    if level < 1:
        raise ArgumentError(f"level must be >= 1, got {level!r}")
    n = level + 1
    t = np.arange(n) / level
    b, db = _bernstein(t)
    pos = np.einsum("ai,bj,pijc->pabc", b, b, cp)  # [patch, v, u]
    du = np.einsum("ai,bj,pijc->pabc", b, db, cp)
    dv = np.einsum("ai,bj,pijc->pabc", db, b, cp)
    nrm = np.cross(du, dv)
    ldu, ldv = np.linalg.norm(du, axis=-1), np.linalg.norm(dv, axis=-1)
    bad = (np.linalg.norm(nrm, axis=-1) <= 1e-4 * ldu * ldv) | (np.minimum(ldu, ldv) <= 1e-5 * np.maximum(ldu, ldv))
    if np.any(bad):
        p_idx, a_idx, b_idx = np.nonzero(bad)
        h = 1e-3
        uu, vv = t[b_idx], t[a_idx]
        du2, dv2 = _eval_derivs(cp[p_idx], np.where(uu < 0.5, uu + h, uu - h), np.where(vv < 0.5, vv + h, vv - h))
        nrm[p_idx, a_idx, b_idx] = np.cross(du2, dv2)
    length = np.linalg.norm(nrm, axis=-1, keepdims=True)
    nrm = nrm / np.where(length > 0, length, 1.0)
    count, per_patch = len(cp), n * n
    uu, vv = np.meshgrid(t, t, indexing="xy")
    texcoords = np.broadcast_to(np.stack([uu, vv], -1).reshape(1, per_patch, 2), (count, per_patch, 2)).reshape(-1, 2)
    a, c = np.meshgrid(np.arange(level), np.arange(level), indexing="ij")
    v00 = (a * n + c).ravel()
    quad = np.concatenate([np.stack([v00, v00 + 1, v00 + n + 1], -1), np.stack([v00, v00 + n + 1, v00 + n], -1)])
    tris = (quad[None] + (np.arange(count) * per_patch)[:, None, None]).reshape(-1, 3)
    flat = pos.reshape(-1, 3)
    area2 = np.linalg.norm(np.cross(flat[tris[:, 1]] - flat[tris[:, 0]], flat[tris[:, 2]] - flat[tris[:, 0]]), axis=-1)
    return flat, nrm.reshape(-1, 3), np.ascontiguousarray(texcoords), tris[area2 > 0]


def newell_to_glut(points: np.ndarray, size: float) -> np.ndarray:
    """Newell's frame -> glutSolidTeapot(size)'s: 0.5 size (x, z - 1.5, -y)."""
    p = np.asarray(points, dtype=np.float64)
    half = 0.5 * size
    return np.stack([half * p[..., 0], half * (p[..., 2] - 1.5), -half * p[..., 1]], axis=-1)


def tessellate_teapot(size: float = 1.0, grid: int = 10):
    """Triangulate the teapot placed as freeglut's ``glutSolidTeapot(size)``.

    Every patch is sampled on a (grid+1) x (grid+1) lattice of its (u, v)
    parameters.  Returns ``(positions, normals, texcoords, indices)``:

    * positions: (N, 3) float32, N = 32 * (grid+1)**2 (patch seams are not
      welded, so each patch owns its vertices),
    * normals: (N, 3) float32 unit outward normals (analytic du x dv),
    * texcoords: (N, 2) float32, the patch parameters (u, v) in [0, 1],
    * indices: (M, 3) uint32 triangles, counter-clockwise seen from outside;
      zero-area triangles at the lid and bottom poles are dropped.

    Output frame: ``(x, y, z) = 0.5 * size * (x_n, z_n - 1.5, -y_n)``, i.e.
    Rx(270 deg) * S(0.5 size) * T(0, 0, -1.5) applied to Newell's data.
    """
    size = float(size)
    if not np.isfinite(size) or size <= 0.0:
        raise ArgumentError(f"size must be a positive finite number, got {size!r}")
    grid = int(grid)
    if grid < 1:
        raise ArgumentError(f"grid must be >= 1, got {grid!r}")

    pos, nrm, texcoords, indices = tessellate_patches(teapot_patches(), grid, axis_poles=True)
    # Newell -> glutSolidTeapot frame (a rotation and a uniform scale: normals turn alike).
    positions = newell_to_glut(pos, size)
    normals = np.stack([nrm[:, 0], nrm[:, 2], -nrm[:, 1]], axis=-1)
    return positions.astype(np.float32), normals.astype(np.float32), texcoords, indices
