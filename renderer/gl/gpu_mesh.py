"""Meshes in GPU memory: one set of buffers and one vertex array object per mesh and
context, created on first use (through a :class:`~renderer.gl.resource_cache.ResourceCache`)
and released when the mesh is garbage collected or the context closes."""

from __future__ import annotations

import moderngl
import numpy as np

from ..scene.mesh import PATCH_SIZE, TRIANGLE_MODES, Mesh

GL_MODES = {
    "points": moderngl.POINTS,
    "lines": moderngl.LINES,
    "line_strip": moderngl.LINE_STRIP,
    "line_loop": moderngl.LINE_LOOP,
    "triangles": moderngl.TRIANGLES,
    "triangle_strip": moderngl.TRIANGLE_STRIP,
    "triangle_fan": moderngl.TRIANGLE_FAN,
    "patches": moderngl.PATCHES,
}


class GpuMesh:
    """The GL objects of one mesh: its buffers, uploaded once, and its vertex array
    object (moderngl ties a VAO to a program, so a mesh drawn by several programs has
    one VAO for each, all sharing the same buffers)."""

    def __init__(self, ctx: moderngl.Context, mesh: Mesh):
        self.ctx = ctx
        self.mode = GL_MODES[mesh.mode]
        self.has_colors = mesh.colors is not None
        self.patches = mesh.mode == "patches"  # 16 control points a patch, tessellated by the GPU
        self.has_texcoords = mesh.texcoords is not None or self.patches  # patches: (u, v) from the TES
        self.has_triangles = mesh.mode in TRIANGLE_MODES
        self.tessellation = mesh.tessellation
        self.has_tangents = getattr(mesh, "tangents", None) is not None
        self.has_texcoords1 = getattr(mesh, "texcoords1", None) is not None
        self.is_points = mesh.mode == "points"
        self.is_lines = mesh.mode in ("lines", "line_strip", "line_loop")
        self.buffers = [ctx.buffer(mesh.positions.tobytes()), ctx.buffer(mesh.normals.tobytes())]
        self.content = [(self.buffers[0], "3f", "in_position"), (self.buffers[1], "3f", "in_normal")]
        if mesh.texcoords is not None:
            self.buffers.append(ctx.buffer(mesh.texcoords.tobytes()))
            self.content.append((self.buffers[-1], "2f", "in_texcoord"))
        if mesh.colors is not None:
            self.buffers.append(ctx.buffer(np.ascontiguousarray(mesh.colors, np.float32).tobytes()))
            self.content.append((self.buffers[-1], "4f", "in_color"))
        for attribute, values, layout in (("in_tangent", getattr(mesh, "tangents", None), "4f"),
                                          ("in_texcoord1", getattr(mesh, "texcoords1", None), "2f")):
            if values is not None:
                self.buffers.append(ctx.buffer(values.tobytes()))
                self.content.append((self.buffers[-1], layout, attribute))
        self.index_buffer = ctx.buffer(mesh.indices.tobytes()) if mesh.indices is not None else None
        self.vertices = mesh.element_count  # what a call draws: indices where there are, else vertices
        self.vertex_count = len(mesh.positions)
        self._vaos: dict = {}  # program (and instance layout) -> vertex array object
        self.instance_buffer: moderngl.Buffer | None = None  # per-instance data of instanced draws
        self.on_release: list = []  # functions of this mesh called when it is released (a pool's slot freed)

    def vao(self, program: moderngl.Program) -> moderngl.VertexArray:
        vao = self._vaos.get(program.glo)
        if vao is None:
            vao = self.ctx.vertex_array(program, self.content, index_buffer=self.index_buffer,
                                        index_element_size=4, skip_errors=True, mode=self.mode)
            self._vaos[program.glo] = vao
        return vao

    def draw(self, program: moderngl.Program, instances: int = 1) -> None:
        if self.patches:
            self.ctx.patch_vertices = PATCH_SIZE
        self.vao(program).render(self.mode, vertices=self.vertices, instances=instances)

    def draw_instanced(self, program: moderngl.Program, data: bytes, count: int, layout: tuple) -> None:
        """Draw ``count`` instances, ``data`` holding each one's attributes as
        ``layout`` = (moderngl format ending in ``/i``, attribute names) says."""
        if self.instance_buffer is None or self.instance_buffer.size < len(data):
            self._drop_instanced()
            self.instance_buffer = self.ctx.buffer(reserve=max(len(data), 2 * (self.instance_buffer.size
                                                                             if self.instance_buffer else 0)))
        self.instance_buffer.write(data)
        key = (program.glo, layout)
        vao = self._vaos.get(key)
        if vao is None:
            vao = self._vaos[key] = self._instanced_vao(program, self.instance_buffer, layout)
        vao.render(self.mode, vertices=self.vertices, instances=count)

    def _instanced_vao(self, program: moderngl.Program, instances: moderngl.Buffer, layout: tuple):
        fmt, names = layout
        return self.ctx.vertex_array(program, [*self.content, (instances, fmt, *names)],
                                     index_buffer=self.index_buffer, index_element_size=4, skip_errors=True,
                                     mode=self.mode)

    def vao_with(self, program: moderngl.Program, instances: moderngl.Buffer, generation: int,
                 layout: tuple) -> moderngl.VertexArray:
        """The mesh's vertex array for ``program`` with per-instance attributes from
        a drawer's frame-wide ``instances`` buffer of ``generation`` (see
        renderer/gl/mesh_pool.py's PooledDraws; ``layout`` as :meth:`draw_instanced`'s),
        for calls with a base instance into it; those over an older buffer are released."""
        key = ("frame", program.glo, layout, generation)
        vao = self._vaos.get(key)
        if vao is None:
            for old in [k for k in self._vaos if isinstance(k, tuple) and k[0] == "frame" and k[3] != generation]:
                self._vaos.pop(old).release()
            vao = self._vaos[key] = self._instanced_vao(program, instances, layout)
        return vao

    def _drop_instanced(self) -> None:
        for key in [k for k in self._vaos if isinstance(k, tuple)]:
            self._vaos.pop(key).release()
        if self.instance_buffer is not None:
            self.instance_buffer.release()
            self.instance_buffer = None

    def release(self) -> None:
        for forget in self.on_release:
            forget(self)
        self.on_release = []
        self._drop_instanced()
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for b in self.buffers:
            b.release()
        if self.index_buffer is not None:
            self.index_buffer.release()
        self.buffers = []
        self.index_buffer = None
