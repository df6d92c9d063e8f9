"""Drawing frames of scenes in one OpenGL context, into whatever target is bound:
the piece the offscreen renderer and the viewer's window share."""

from __future__ import annotations

from dataclasses import replace

from ..gl.context import GLContext, gl_info
from ..gl.draw import SceneDrawer
from .frame import Frame, setup_frame
from .passes import ColorPass


class FrameRenderer:
    """Owns the GL caches of one context (programs, mesh buffers, textures) and
    executes passes (:mod:`renderer.render.passes`) on frames. Call its methods
    with the context current (``with gl.ctx:``)."""

    def __init__(self, gl: GLContext, limits: dict | None = None):
        self.gl = gl
        self.limits = limits if limits is not None else gl_info(gl.ctx)
        self.drawer = SceneDrawer(gl.ctx, self.limits)

    @staticmethod
    def frame(scene, camera, aspect: float, object_transform=None) -> Frame:
        return setup_frame(scene, camera, aspect, object_transform)

    def draw(self, frame: Frame, render_pass) -> None:
        """Draw ``frame`` with ``render_pass``; a colour pass of a frame with an
        Environment first draws it as the background (if it says so) and lights
        PbrMaterial surfaces with it."""
        environment = getattr(frame, "environment", None)
        if isinstance(render_pass, ColorPass) and environment is not None:
            if not render_pass.environment:
                render_pass = replace(render_pass, environment=True)
            if environment.background:
                self.drawer.draw_background(frame, render_pass.background_variant())
        self.drawer.draw(frame, render_pass)

    def update_render_textures(self, scene, frame: Frame, options) -> None:
        """Draw the image of every render texture the frame's materials use (each
        from its own camera, of its own scene or this one) into its texture, before
        the frame that shows it (see :mod:`renderer.render.render_texture`)."""
        from .render_texture import update_render_textures

        update_render_textures(self, scene, frame, options)

    @property
    def failed(self) -> bool:
        """Whether a program failed to compile in this context (moderngl then
        leaves a stray object behind, so the context must not be pooled)."""
        return self.drawer.programs.failed

    def release(self) -> None:
        self.drawer.release()
