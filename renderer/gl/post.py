"""Passes over images on the GPU: ping-pong float textures, a full-screen triangle,
compute dispatches, and the float targets the scene is drawn into first.

:class:`PostProcessor` runs the steps of a chain (:mod:`renderer.render.post`
describes them as data; this module knows them by their attributes: ``stages``,
``defines``, ``uniforms``, ``compute``). The image lives in RGBA32F textures, so
nothing is clamped or quantized between steps; the last one is read back as float.
"""

from __future__ import annotations

import moderngl
import numpy as np

from .programs import ProgramLibrary

SURFACE_BACKGROUND = 1e30  # the depth of "nothing drawn" in the surface texture
IMAGE_UNIT = 0  # texture units: the image so far, the surfaces
SURFACE_UNIT = 1
LOCAL_SIZE = 16  # of the compute shaders' work groups (16 x 16)


class PostProcessor:
    """The textures and framebuffers of passes over a ``width`` x ``height`` image,
    and the code that runs a chain's steps on them."""

    def __init__(self, ctx: moderngl.Context, programs: ProgramLibrary, width: int, height: int):
        self.ctx = ctx
        self.programs = programs
        self.size = (width, height)
        self.images = [self._texture() for _ in range(2)]
        for texture in self.images:
            texture.filter = (moderngl.LINEAR, moderngl.LINEAR)  # FXAA samples between texels
        self.image_fbos = [ctx.framebuffer(color_attachments=[t]) for t in self.images]
        self.surface = self._texture()
        self._surface_depth = ctx.depth_renderbuffer(self.size)
        self.surface_fbo = ctx.framebuffer(color_attachments=[self.surface], depth_attachment=self._surface_depth)
        self._vaos: dict[int, moderngl.VertexArray] = {}

    def _texture(self) -> moderngl.Texture:
        texture = self.ctx.texture(self.size, 4, dtype="f4")
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        texture.repeat_x = texture.repeat_y = False
        return texture

    # inputs ---------------------------------------------------------------------------
    def use_surface(self) -> None:
        """Bind the surface target (normals and depth) for drawing, cleared."""
        self.surface_fbo.use()
        self.ctx.viewport = (0, 0, *self.size)
        self.surface_fbo.clear(0.0, 0.0, 0.0, SURFACE_BACKGROUND, depth=1.0)

    def resolve(self, framebuffer: moderngl.Framebuffer) -> None:
        """Copy (and resolve, if multisampled) a drawn frame into the first image."""
        self.ctx.copy_framebuffer(self.image_fbos[0], framebuffer)

    def upload(self, image: np.ndarray, surface: np.ndarray | None = None) -> None:
        """A float (H, W, 4) image, top row first, as the first image (and a surface,
        normals and depth, where given)."""
        self.images[0].write(np.ascontiguousarray(image[::-1], np.float32).tobytes())
        if surface is not None:
            self.surface.write(np.ascontiguousarray(surface[::-1], np.float32).tobytes())

    # running --------------------------------------------------------------------------
    def run(self, steps) -> int:
        """Run the steps in order, each from one image into the other; returns the
        index of the image that holds the result."""
        current = 0
        for step in steps:
            target = 1 - current
            program = self.programs.program(dict(step.stages), dict(step.defines))
            self.images[current].use(IMAGE_UNIT)
            self.surface.use(SURFACE_UNIT)
            _set(program, "image", IMAGE_UNIT)
            _set(program, "surface", SURFACE_UNIT)
            _set(program, "resolution", tuple(float(x) for x in self.size))
            for name, value in step.uniforms:
                _set(program, name, value)
            if step.compute:
                self.images[target].bind_to_image(0, read=False, write=True)
                w, h = self.size
                program.run(group_x=-(-w // LOCAL_SIZE), group_y=-(-h // LOCAL_SIZE))
                self.ctx.memory_barrier()
            else:
                self.image_fbos[target].use()
                self.ctx.viewport = (0, 0, *self.size)
                self.ctx.disable(moderngl.DEPTH_TEST)
                self._vao(program).render(moderngl.TRIANGLES, vertices=3)
                self.ctx.enable(moderngl.DEPTH_TEST)
            current = target
        return current

    def read(self, index: int) -> np.ndarray:
        """Image ``index`` as float32 (H, W, 4), top row first."""
        w, h = self.size
        data = self.images[index].read(alignment=1)
        return np.frombuffer(data, dtype=np.float32).reshape(h, w, 4)[::-1].copy()

    def _vao(self, program) -> moderngl.VertexArray:
        vao = self._vaos.get(program.glo)
        if vao is None:
            vao = self._vaos[program.glo] = self.ctx.vertex_array(program, [])
        return vao

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for obj in (*self.image_fbos, *self.images, self.surface_fbo, self.surface, self._surface_depth):
            obj.release()
        self.image_fbos = self.images = []


def _set(program, name: str, value) -> None:
    member = program.get(name, None)
    if member is None:
        return
    if isinstance(value, tuple) and getattr(member, "array_length", 1) > 1:
        member.value = value
    elif isinstance(value, tuple) and len(value) == 1:
        member.value = value[0]
    else:
        member.value = value
