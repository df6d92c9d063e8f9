"""A matrix stack with OpenGL's semantics (``glPushMatrix``/``glPopMatrix``)."""

from __future__ import annotations

import numpy as np

from . import transforms
from ..errors import MatrixStackError
from .checks import matrix4


class MatrixStack:
    """A stack of 4x4 matrices whose operations all right-multiply the top, as the
    OpenGL matrix calls do: after ``translate`` then ``rotate``, a vertex is rotated
    first and translated second.
    """

    def __init__(self, initial=None):
        top = np.eye(4) if initial is None else _as_matrix(initial)
        self._stack: list[np.ndarray] = [top]

    @property
    def top(self) -> np.ndarray:
        """The current matrix (a copy; change it through the methods)."""
        return self._stack[-1].copy()

    def peek(self) -> np.ndarray:
        """The current matrix itself, read-only (no copy: for traversals that only
        read it)."""
        top = self._stack[-1]
        top.setflags(write=False)
        return top

    @property
    def depth(self) -> int:
        """How many entries the stack holds (1 when nothing is pushed)."""
        return len(self._stack)

    def __len__(self) -> int:
        return len(self._stack)

    def push(self) -> "MatrixStack":
        """Duplicate the top entry."""
        self._stack.append(np.array(self._stack[-1]))
        return self

    def pop(self) -> np.ndarray:
        """Remove the top entry and return it; the last entry cannot be popped."""
        if len(self._stack) == 1:
            raise MatrixStackError("pop on a matrix stack that has nothing pushed")
        return self._stack.pop()

    def load(self, m) -> "MatrixStack":
        """Replace the top with ``m`` (``glLoadMatrix``)."""
        self._stack[-1] = _as_matrix(m)
        return self

    def load_identity(self) -> "MatrixStack":
        return self.load(np.eye(4))

    def mult(self, m) -> "MatrixStack":
        """``top = top @ m`` (``glMultMatrix``)."""
        self._stack[-1] = self._stack[-1] @ _as_matrix(m)
        return self

    def push_mult(self, m: np.ndarray) -> "MatrixStack":
        """``push()`` then ``mult(m)`` in one step, for a trusted 4x4 float array."""
        self._stack.append(self._stack[-1] @ m)
        return self

    def translate(self, x: float, y: float, z: float) -> "MatrixStack":
        return self.mult(transforms.translate(x, y, z))

    def rotate(self, axis, degrees: float) -> "MatrixStack":
        return self.mult(transforms.rotate(axis, degrees))

    def scale(self, x: float, y: float, z: float) -> "MatrixStack":
        return self.mult(transforms.scale(x, y, z))


def _as_matrix(m) -> np.ndarray:
    # Not required finite: the scene-file reader checks the top for overflow itself.
    return matrix4(m, "matrix", finite=False)
