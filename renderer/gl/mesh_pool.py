"""Geometry pooled into shared buffers, so that runs of objects with meshes of their
own are drawn in one multi-draw-indirect call (GL 4.3's glMultiDrawElementsIndirect)
instead of one call each.

A :class:`MeshPool` holds the vertex attributes and indices of many indexed meshes
of one layout (the same attributes, the same primitive mode) back to back: one
buffer per attribute, one index buffer. A mesh is copied in on the GPU
(``copy_buffer`` from its own buffers, which it keeps for the calls that draw it
alone) the first time it is drawn pooled, and each has its *slot*: where its
indices start, how many there are, and the base vertex added to them. The pool
grows by doubling (the old contents copied over; :attr:`generation` changes, so
vertex arrays over the old buffers are made again) and is compacted when most of
what it holds belongs to meshes that are gone.

:class:`PooledDraws` is the per-frame side: the instance rows and draw commands of
every pooled call of a frame, written into two buffers once before the first of
them (writing a buffer between calls makes llvmpipe wait for the calls before it),
each call then drawing its own range of commands."""

from __future__ import annotations

import weakref

import moderngl
import numpy as np

INDEX_SIZE = 4  # bytes: every GpuMesh's indices are uint32
COMMAND = np.dtype([("count", "<u4"), ("instances", "<u4"), ("first_index", "<u4"), ("base_vertex", "<i4"),
                    ("base_instance", "<u4")])  # DrawElementsIndirectCommand, 20 bytes


def pool_signature(gpu) -> tuple | None:
    """What meshes must share to be drawn from one pool in one call (their
    attributes' formats and names, and their primitive mode), or None for a mesh
    that is never pooled: patches (one object a call), meshes without indices."""
    if gpu.patches or gpu.index_buffer is None:
        return None
    return (gpu.mode, tuple((fmt, name) for _, fmt, name in gpu.content))


class MeshPool:
    """The pooled buffers of one :func:`pool_signature`."""

    def __init__(self, ctx: moderngl.Context, signature: tuple, capacity_vertices: int = 1 << 14,
                 capacity_indices: int = 1 << 16):
        self.ctx, self.signature = ctx, signature
        self.mode = signature[0]
        self.formats = [(fmt, name, 4 * int(fmt[:-1])) for fmt, name in signature[1]]  # "3f" -> 12 bytes
        self.generation = 0
        self._slots: dict[int, tuple[weakref.ref, tuple[int, int, int]]] = {}  # id(gpu) -> (ref, slot)
        self._vertices = self._indices = 0  # used
        self._dead_indices = 0
        self._allocate(capacity_vertices, capacity_indices)
        self._vaos: dict = {}  # (program, instance layout, instance buffer) -> vertex array

    def _allocate(self, vertices: int, indices: int) -> None:
        self.capacity_vertices, self.capacity_indices = vertices, indices
        self.buffers = [self.ctx.buffer(reserve=vertices * size) for _, _, size in self.formats]
        self.index_buffer = self.ctx.buffer(reserve=indices * INDEX_SIZE)

    def slot(self, gpu) -> tuple[int, int, int]:
        """(first index, index count, base vertex) of ``gpu`` in the pool, copied in
        on first use."""
        entry = self._slots.get(id(gpu))
        if entry is not None and entry[0]() is gpu:
            return entry[1]
        vertices, indices = gpu.vertex_count, gpu.vertices
        if self._vertices + vertices > self.capacity_vertices or self._indices + indices > self.capacity_indices:
            self._grow(vertices, indices)
        gpu.on_release.append(self.release_mesh)  # its slot is freed when it is released
        return self._place(gpu, indices)

    def _place(self, gpu, indices: int) -> tuple[int, int, int]:
        """Copy ``gpu`` in after what the pool holds (there is room) and note its slot;
        the mesh only weakly (its identity: an id is reused once the object is gone)."""
        slot = (self._indices, indices, self._vertices)
        self._copy_in(gpu, slot)
        self._vertices += gpu.vertex_count
        self._indices += indices
        self._slots[id(gpu)] = (weakref.ref(gpu), slot)
        return slot

    def _copy_in(self, gpu, slot) -> None:
        first_index, indices, base_vertex = slot
        own = {name: buffer for buffer, _, name in gpu.content}
        for (_, name, size), pooled in zip(self.formats, self.buffers):
            self.ctx.copy_buffer(pooled, own[name], size=gpu.vertex_count * size, write_offset=base_vertex * size)
        self.ctx.copy_buffer(self.index_buffer, gpu.index_buffer, size=indices * INDEX_SIZE,
                             write_offset=first_index * INDEX_SIZE)

    def release_mesh(self, gpu) -> None:
        """``gpu`` is being released: its slot is free (the space is reclaimed when
        the pool is compacted)."""
        entry = self._slots.get(id(gpu))
        if entry is not None and entry[0]() is gpu:
            del self._slots[id(gpu)]
            self._dead_indices += entry[1][1]

    def _grow(self, vertices: int, indices: int) -> None:
        """Room for ``vertices`` and ``indices`` more: compacted to the live meshes
        when at least half of what is held is dead, else doubled."""
        live = [(gpu, slot) for ref, slot in self._slots.values() if (gpu := ref()) is not None]
        compact = self._dead_indices * 2 >= max(self._indices, 1)
        need_v = (sum(g.vertex_count for g, _ in live) if compact else self._vertices) + vertices
        need_i = (sum(s[1] for _, s in live) if compact else self._indices) + indices
        capacity_v, capacity_i = self.capacity_vertices, self.capacity_indices
        while capacity_v < need_v:
            capacity_v *= 2
        while capacity_i < need_i:
            capacity_i *= 2
        old_buffers, old_index = self.buffers, self.index_buffer
        self._allocate(capacity_v, capacity_i)
        if compact:  # from each live mesh's own buffers, in a new order
            self._slots.clear()
            self._vertices = self._indices = self._dead_indices = 0
            for gpu, (_, count, _) in live:
                self._place(gpu, count)
        else:  # the old contents as they were: slots keep their places
            for (_, _, size), old, new in zip(self.formats, old_buffers, self.buffers):
                if self._vertices:
                    self.ctx.copy_buffer(new, old, size=self._vertices * size)
            if self._indices:
                self.ctx.copy_buffer(self.index_buffer, old_index, size=self._indices * INDEX_SIZE)
        for buffer in (*old_buffers, old_index):
            buffer.release()
        self._drop_vaos()
        self.generation += 1

    def vao_with(self, program: moderngl.Program, instances: moderngl.Buffer, generation: int,
                 layout: tuple) -> moderngl.VertexArray:
        """The pool's vertex array for ``program`` with per-instance attributes from
        ``instances`` (``layout`` = (moderngl format ending in ``/i``, names)), of
        the :class:`PooledDraws` ``generation`` that made that buffer."""
        key = (program.glo, layout, generation)
        vao = self._vaos.get(key)
        if vao is None:
            fmt, names = layout
            content = [(buffer, f, name) for buffer, (f, name, _) in zip(self.buffers, self.formats)]
            vao = self._vaos[key] = self.ctx.vertex_array(
                program, [*content, (instances, fmt, *names)], index_buffer=self.index_buffer,
                index_element_size=INDEX_SIZE, skip_errors=True, mode=self.mode)
        return vao

    def _drop_vaos(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()

    def forget_instances(self, generation: int) -> None:
        """Vertex arrays over the instance buffer of ``generation``, being released."""
        for key in [k for k in self._vaos if k[2] == generation]:
            self._vaos.pop(key).release()

    def release(self) -> None:
        self._drop_vaos()
        for buffer in (*self.buffers, self.index_buffer):
            buffer.release()
        self.buffers, self._slots = [], {}


class MeshPools:
    """A drawer's pools, one per :func:`pool_signature`."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._pools: dict[tuple, MeshPool] = {}

    def of(self, gpu) -> MeshPool | None:
        signature = pool_signature(gpu)
        if signature is None:
            return None
        pool = self._pools.get(signature)
        if pool is None:
            pool = self._pools[signature] = MeshPool(self.ctx, signature)
        return pool

    def generations(self) -> tuple:
        """Changes whenever a pool is created, grows or is compacted (slots move)."""
        return tuple((id(pool), pool.generation) for pool in self._pools.values())

    def forget_instances(self, generation: int) -> None:
        for pool in self._pools.values():
            pool.forget_instances(generation)

    def release(self) -> None:
        for pool in self._pools.values():
            pool.release()
        self._pools.clear()


class PooledDraws:
    """The instance rows and draw commands of one frame's pooled calls, in two
    buffers written once (grown when a frame needs more)."""

    def __init__(self, ctx: moderngl.Context, pools: MeshPools):
        self.ctx, self.pools = ctx, pools
        self.instances: moderngl.Buffer | None = None
        self.commands: moderngl.Buffer | None = None
        self.generation = 0  # of the instance buffer: vertex arrays over it are made again when it changes

    def write(self, rows: bytes, commands: np.ndarray) -> None:
        if self.instances is None or self.instances.size < len(rows):
            old = self.generation
            self.instances = self._fit(self.instances, rows)
            self.generation += 1
            self.pools.forget_instances(old)  # (a GpuMesh drops its own when it meets the new generation)
        else:
            self.instances.write(rows)
        self.commands = self._fit(self.commands, commands.tobytes())

    def _fit(self, buffer, data: bytes):
        if buffer is None or buffer.size < len(data):
            size = max(len(data), 2 * buffer.size if buffer is not None else 0, 1024)
            if buffer is not None:
                buffer.release()
            buffer = self.ctx.buffer(reserve=size)
        buffer.write(data)
        return buffer

    def release(self) -> None:
        for buffer in (self.instances, self.commands):
            if buffer is not None:
                buffer.release()
        self.instances = self.commands = None
