"""Every error type the renderer raises on purpose, in one place.

Every error a user can cause derives from :class:`RendererError`, so callers (and the
command line) can catch one type and print one clear line. Errors about a bad
argument also derive from the built-in type Python code expects for it
(``ValueError``, ``TypeError``, ``IndexError``), so ``except ValueError`` keeps working.
"""

from __future__ import annotations


class RendererError(Exception):
    """Base class of every error the renderer raises on purpose."""


class RendererWarning(UserWarning):
    """A call that works but most likely does not do what was meant (a field of
    view that looks like radians, a camera with everything behind it); the
    message says what to do instead."""


class ArgumentError(RendererError, ValueError):
    """A value that is not allowed for the argument named in the message."""


class ArgumentTypeError(RendererError, TypeError):
    """A value of the wrong type for the argument named in the message."""


class GLUnavailableError(RendererError):
    """No usable OpenGL implementation could be found or started."""


class ShaderError(RendererError):
    """A GLSL shader failed to compile or link (the message names the stage, file and line)."""


class SizeError(ArgumentError):
    """A framebuffer or texture size that is impossible or beyond the GL's limits."""


class MeshError(ArgumentError):
    """Mesh data that cannot be drawn (wrong shapes, NaN, indices out of range)."""


class TextureError(ArgumentError):
    """An image that cannot be a texture (unreadable, wrong shape or type)."""


class FileAccessError(RendererError, OSError):
    """A file that must not or cannot be read: not a regular file (a FIFO, a device,
    a directory), larger than its budget, or outside the folders a sandboxed scene may
    read (that message never says whether the file exists)."""


class OutputError(RendererError, OSError):
    """An output that cannot be written: an absolute or ``..`` name from a scene file,
    a target that is not a regular file, a missing or read-only folder, an image format
    Pillow cannot write, a full disk."""


class BudgetError(ArgumentError):
    """A resource budget (:class:`~renderer.scene.budgets.Budgets`) that a scene or a
    call would exceed; the message names the budget and how to raise it."""


class MissingExtraError(RendererError, ImportError):
    """An optional dependency that is not installed; the message names the extra
    that installs it (``pip install 'cse167-renderer[web]'``)."""


class EventError(ArgumentError):
    """A malformed input event from a remote view (a browser tab, a notebook
    widget): the server drops it with a log line."""


class RenderTimeout(RendererError, TimeoutError):
    """A render that ran longer than its time limit (``--timeout``)."""


class ForkError(GLUnavailableError):
    """OpenGL used in a process forked from one that had already used OpenGL (the
    child would block forever inside the driver); use the ``spawn`` start method."""


class MatrixStackError(RendererError, IndexError):
    """Popping the last entry of a :class:`~renderer.math.matrix_stack.MatrixStack`."""


class SceneError(RendererError):
    """A problem in a scene file, located by file and line.

    ``str(error)`` is ``"path:line: message"``, the form compilers use, so editors can
    jump to the line.
    """

    def __init__(self, message: str, path: str | None = None, line: int | None = None):
        self.message = message
        self.path = path
        self.line = line
        super().__init__(self._format())

    def _format(self) -> str:
        if self.path is None:
            return self.message
        if self.line is None:
            return f"{self.path}: {self.message}"
        return f"{self.path}:{self.line}: {self.message}"


class MeshFileError(SceneError, MeshError):
    """Geometry in a model file that cannot be drawn (a NaN or infinite vertex):
    a :class:`MeshError` that names the file (``str(error)`` is ``"path: message"``),
    raised alike for every format :func:`renderer.load` reads."""


class SceneBudgetError(SceneError, BudgetError):
    """A budget that a scene file (or key script) would exceed, located by file and line."""


class SizeBudgetError(SizeError, BudgetError):
    """A framebuffer of more pixels x samples than ``Budgets.max_pixel_samples``."""
