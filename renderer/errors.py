"""Error types raised by the renderer.

Every error a user can cause derives from :class:`RendererError`, so callers (and the
command line) can catch one type and print one clear line.
"""

from __future__ import annotations


class RendererError(Exception):
    """Base class of every error the renderer raises on purpose."""


class GLUnavailableError(RendererError):
    """No usable OpenGL implementation could be found or started."""


class ShaderError(RendererError):
    """A GLSL shader failed to compile or link."""


class SizeError(RendererError, ValueError):
    """A framebuffer or texture size that is impossible or beyond the GL's limits."""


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
