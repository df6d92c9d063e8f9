"""Drawing a frame into whatever framebuffer is bound: the one piece of rendering
code shared by every target (offscreen images, depth, the window). What is drawn
and with which program is said by a pass (:mod:`renderer.render.passes`): this
module only executes it."""

from __future__ import annotations

import weakref
from struct import error as struct_error

import moderngl
import numpy as np

from ..errors import ShaderError
from ..math import transforms
from ..scene.light import MAX_LIGHTS, SpotLight
from ..scene.mesh import MAX_INSTANCES, MAX_TESSELLATION
from ..scene.pbr_material import PbrMaterial
from .context import GL_43, collect_garbage, gl_info
from .gpu_mesh import GpuMesh
from .gpu_texture import GpuTexture, gpu_texture
from .mesh_pool import COMMAND, MeshPools, PooledDraws, pool_signature
from .pacing import DrawPacer
from .programs import ProgramLibrary, library_of
from .resource_cache import ResourceCache

_F4 = np.float32
NO_SPOT = -2.0  # cos(cutoff) below -1: no cone
LIGHTS_BINDING = 0  # the uniform-buffer binding point of the Lights block
SHADOWS_BINDING = 1  # ... of the Shadows block


def _instance_layout(normals: bool, ids: bool) -> tuple[str, tuple[str, ...]]:
    """The per-instance attributes of an instanced draw (shaders/mesh.vert,
    depth.vert, gbuffer.vert): (moderngl format, names). Materials come in a
    uniform block instead (see :func:`_instance_materials`), each instance's row
    of it by ``instance_material``, its number in its call."""
    parts = [("16f", "instance_model_view")] + [("9f", "instance_normal_matrix")] * normals \
        + [("1i", "instance_object_id")] * ids + [("1i", "instance_material")]
    return " ".join(f for f, _ in parts) + "/i", tuple(n for _, n in parts)


# (uses normals, ids) -> (moderngl format, attribute names)
INSTANCE_LAYOUTS = {(n, i): _instance_layout(n, i) for n in (True, False) for i in (True, False)}
_LOCAL_INDEX = np.arange(MAX_INSTANCES, dtype=np.int32).view(_F4)[:, None]  # instance_material, as float32 bits
INSTANCE_MATERIALS_BINDING = 2  # the uniform-buffer binding point of the InstanceMaterials block
_INSTANCE_BLOCK_SIZE = MAX_INSTANCES * 64  # bytes: the block as include/material.glsl declares it


def light_block(view: np.ndarray, lights) -> tuple[bool, bytes]:
    """The Lights uniform block (shaders/include/lights.glsl, std140): MAX_LIGHTS
    records of four vec4s (position, colour, attenuation, spot), in eye space.
    Returns (any spot light, bytes)."""
    block = np.zeros((MAX_LIGHTS, 4, 4), _F4)
    block[:, 2, 0] = 1.0  # attenuation kc
    block[:, 3, 3] = NO_SPOT
    any_spot = False
    for i, placed in enumerate(lights):
        light = placed.light
        to_eye = view @ placed.world
        h = to_eye @ light.homogeneous()
        if light.homogeneous()[3] != 0.0:
            h = np.append(h[:3] / h[3], 1.0)
        else:
            h[3] = 0.0
        position, color, attenuation, spot = block[i]
        position[:] = h
        color[:3] = light.radiance  # colour x intensity
        attenuation[:3] = light.attenuation
        if isinstance(light, SpotLight) and light.cutoff != 180.0:
            # OpenGL transforms the spot direction by the model-view's upper 3x3.
            d = to_eye[:3, :3] @ np.asarray(light.direction)
            spot[:3] = d / np.linalg.norm(d)
            spot[3] = np.cos(np.radians(light.cutoff))
            color[3] = light.exponent
            any_spot = True
    return any_spot, block.tobytes()


class SceneDrawer:
    """Executes passes with the programs in ``shaders/``; owns the per-context
    caches (mesh buffers, textures, uniform handles) and uses the context's program
    library (:func:`~renderer.gl.programs.library_of`), which outlives it."""

    def __init__(self, ctx: moderngl.Context, limits: dict | None = None):
        self.ctx = ctx
        if limits is None:
            limits = gl_info(ctx)
        # The context's library: compiled programs outlive the drawer (a pooled context
        # keeps them for the next renderer; the context's destruction releases them).
        shared = library_of(ctx)
        self._owns_programs = shared is None  # ctx.extra taken by someone else: a library of its own
        self.programs = shared if shared is not None else ProgramLibrary(ctx)
        self.meshes: ResourceCache[GpuMesh] = ResourceCache(lambda mesh: GpuMesh(ctx, mesh))
        self.textures: ResourceCache[GpuTexture] = ResourceCache(lambda tex: gpu_texture(ctx, tex, limits))
        self._uniform_cache: dict[int, _Uniforms] = {}
        self._light_buffer: moderngl.Buffer | None = None
        self._instance_buffer: moderngl.Buffer | None = None  # the frame's InstanceMaterials blocks
        self._uniform_alignment = int(limits.get("uniform_buffer_offset_alignment", 256))
        self._shadow_buffer: moderngl.Buffer | None = None
        self._variants: dict = {}  # variant key -> program
        self._lights_seen = None  # (any spot light, light count) of the first frame with lights
        self._lights_changed = False  # a later frame's differed: compile variants with their companions
        self._record_memo: dict = {}  # (pass, ...) -> {(material, key, mesh) -> _DrawRecord}: see _records_of
        self._batch_memo: dict = {}  # (records, culling, winding, flags) -> the calls: see _batches_of
        self._interned_variants: dict = {}
        self._background_vaos: dict = {}  # program -> the attribute-less vertex array of draw_background
        self.pools = MeshPools(ctx)  # geometry of objects drawn many meshes a call
        self._pooled = PooledDraws(ctx, self.pools)  # the frame's instance rows and commands of those calls
        self.draw_calls = 0  # in the last draw()
        self.pacer = DrawPacer(ctx)  # the GPU kept close behind, so signals are handled between draw calls
        self.instancing = True  # draw objects sharing a mesh and a program in one call (off: one call each)
        # Indirect draws (a base instance: GL 4.2; multi-draw-indirect: GL 4.3; EGL and OSMesa on Mesa
        # give 4.5, a window may give less, macOS 4.1): instanced calls draw from rows written once a
        # frame, and objects on different meshes of one layout share a call (with instancing only).
        self.indirect = ctx.version_code >= GL_43
        self.multi_draw = self.indirect
        self.count_primitives = False  # count the primitives generated (a GL query) in each draw()
        self.primitives: int | None = None  # in the last draw(), where counted
        self._query = None
        self.point_size_range = limits.get("point_size_range", (1.0, 1.0))
        self.line_width_range = limits.get("line_width_range", (1.0, 1.0))

    def program(self, variant):
        """The program of a variant key (see :mod:`renderer.render.variants`),
        compiled on first use: alone while the frames' lights have stayed as the
        first frame had them (a render, a dataset: programs only for the variants
        a frame needs), with its companions (every light capacity, with and without
        spot-light code) once they have changed (a viewer turning lights on and
        off: the first change compiles them all, so later ones compile nothing)."""
        prog = self._variants.get(variant)
        if prog is None:
            if self._lights_changed:
                for companion in variant.companions():
                    if ProgramLibrary.key(companion.stages, companion.defines()) not in self.programs:
                        self.programs.program(companion.stages, companion.defines())
            prog = self._variants[variant] = self.programs.program(variant.stages, variant.defines())
        return prog

    def draw(self, frame, render_pass) -> None:
        """Draw every drawable of ``frame`` with ``render_pass`` into the bound
        framebuffer (already cleared by the caller).

        Consecutive objects that share a mesh and a program are drawn in one
        instanced call where the pass allows it (see :func:`draw_batches`). Each
        object's material sets the point size, line width and wireframe of its call
        (see :class:`_Sizes`); a wireframe is never back-face culled (the back
        faces show through it); the pass's ``ids`` go to ``object_id``."""
        ctx = self.ctx
        self.meshes.collect()
        self.textures.collect()
        collect_garbage(ctx)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        ctx.cull_face = "back"
        ctx.front_face = "ccw"
        self.draw_calls = 0
        self.primitives = 0 if self.count_primitives else None
        drawables = frame.drawables
        if not drawables:
            return
        if self.count_primitives:
            if self._query is None:  # one query, reused: moderngl's queries have no release()
                self._query = ctx.query(primitives=True)
            with self._query:
                self._draw(frame, render_pass, drawables)
            self.primitives = self._query.primitives
        else:
            self._draw(frame, render_pass, drawables)

    def _draw(self, frame, render_pass, drawables) -> None:
        ctx = self.ctx
        lights, materials = render_pass.uses_lights, render_pass.uses_materials
        any_spot = False
        if lights:
            any_spot, block = _once_a_frame(frame, "lights", lambda: light_block(frame.view, frame.lights))
            if self._light_buffer is None:
                self._light_buffer = ctx.buffer(reserve=len(block))
            self._light_buffer.write(block)
            self._light_buffer.bind_to_uniform_block(LIGHTS_BINDING)
        shadows = getattr(render_pass, "shadows", None)
        if shadows is not None:
            if self._shadow_buffer is None or self._shadow_buffer.size != len(shadows.block):
                if self._shadow_buffer is not None:
                    self._shadow_buffer.release()
                self._shadow_buffer = ctx.buffer(reserve=len(shadows.block))
            self._shadow_buffer.write(shadows.block)
            self._shadow_buffer.bind_to_uniform_block(SHADOWS_BINDING)
            shadows.texture.use(SHADOW_UNIT)
        gpus = [self.meshes.get(d.mesh) for d in drawables]
        if lights:
            seen = (any_spot, len(frame.lights))
            if self._lights_seen is None:
                self._lights_seen = seen
            elif seen != self._lights_seen:
                self._lights_changed = True
        records = self._records_of(render_pass, drawables, gpus, any_spot, len(frame.lights))
        cull_back, mirrored = frame.cull_back.tolist(), frame.mirrored.tolist()
        blended = getattr(frame, "blended", None) if materials else None
        blended = blended.tolist() if blended is not None else None
        batches, pooled_layout = self._batches_of(records, cull_back, mirrored,
                                                  self.instancing and render_pass.instancing)
        model_views, model_view_bytes = _once_a_frame(frame, "model_views", lambda: _rows(frame.model_views))  # (N, 16)
        # normal matrices where the pass lights or outputs normals, or a program of it (a user's
        # vertex stage in a depth pass) reads them
        normals = render_pass.uses_normals or any(getattr(r.variant, "needs_normals", False) for r in records)
        normal_matrices, normal_bytes = None, b""
        if normals:  # (N, 9)
            normal_matrices, normal_bytes = _once_a_frame(frame, "normal_matrices",
                                                          lambda: _rows(_normal_matrices(frame.model_views)))
        projection = _bytes(frame.projection.T)
        ids = render_pass.ids
        layout = INSTANCE_LAYOUTS[(normals, ids is not None)]
        block_offsets = self._instance_materials(records, batches) if materials else {}
        pooled = self._write_pooled(pooled_layout, model_views, normal_matrices if normals else None, ids)
        pass_uniforms = dict(getattr(render_pass, "uniforms", {}))
        pass_uniforms["viewport"] = tuple(float(x) for x in ctx.viewport)
        pass_uniforms["viewport_size"] = tuple(float(x) for x in ctx.viewport[2:])
        ready: dict[int, _Uniforms] = {}  # programs given this frame's uniforms
        written = None  # the program whose per-object writers are at hand
        last_material = None
        last_program = None
        culling, clockwise, blending = False, False, False
        environment = getattr(frame, "environment", None) if materials else None
        if environment is not None:
            self.textures.get(environment.texture).use(ENVIRONMENT_UNIT)
        fbo = ctx.fbo
        sizes = _Sizes(ctx, self.point_size_range, self.line_width_range, render_pass.wireframe)
        pacer = self.pacer
        pacer.start()
        bias = getattr(render_pass, "depth_bias", None)
        if bias is not None:
            ctx.polygon_offset = bias
        try:
            for record, members in batches:
                variant = record.variant
                if variant is None:  # the pass leaves these objects out
                    continue
                first = members[0]
                blend = blended is not None and blended[first]
                if blend != blending:
                    _blending(ctx, fbo, blend)
                    blending = blend
                m, gpu = drawables[first].material, record.gpu
                sizes.apply(m, gpu, render_pass.wireframe)
                cull = cull_back[first] and not sizes.wireframe
                cw = mirrored[first]
                if cull != culling:
                    (ctx.enable if cull else ctx.disable)(moderngl.CULL_FACE)
                    culling = cull
                if cw != clockwise:
                    ctx.front_face = "cw" if cw else "ccw"
                    clockwise = cw
                instanced = len(members) > 1
                prog = record.instanced_program if instanced else record.program
                if prog is None:
                    prog = self.program(variant.instancing() if instanced else variant)
                    if instanced:
                        record.instanced_program = prog
                    else:
                        record.program = prog
                u = ready.get(prog.glo)
                if u is None:
                    u = ready[prog.glo] = self._uniforms(prog)
                    u.write("projection", projection)
                    if lights:
                        u.set("num_lights", len(frame.lights))
                        u.bind_block("Lights", LIGHTS_BINDING)
                    for name, value in pass_uniforms.items():
                        u.value(name, value)
                    if environment is not None:
                        _environment_uniforms(u, frame.view, environment)
                    if shadows is not None:
                        u.bind_block("Shadows", SHADOWS_BINDING)
                        u.set("shadow_atlas", SHADOW_UNIT)
                if record.samplers and (instanced or m is not last_material or prog is not last_program):
                    self._bind_samplers(u, record.samplers)
                if instanced:
                    if materials:
                        self._instance_buffer.bind_to_uniform_block(INSTANCE_MATERIALS_BINDING,
                                                                    offset=block_offsets[first],
                                                                    size=_INSTANCE_BLOCK_SIZE)
                        u.bind_block("InstanceMaterials", INSTANCE_MATERIALS_BINDING)
                    call = pooled.get(first)
                    if call is not None:  # rows and commands written before the frame's first call
                        source, start, count = call  # a pool (many meshes) or the one mesh's own buffers
                        source.vao_with(prog, self._pooled.instances, self._pooled.generation, layout) \
                            .render_indirect(self._pooled.commands, source.mode, count=count, first=start)
                    else:  # a mesh without indices: its rows written now
                        data = _instance_rows(members, model_views, normal_matrices if normals else None, ids)
                        gpu.draw_instanced(prog, data.tobytes(), len(members), layout)
                    last_material = None
                else:
                    if u is not written:
                        written = u
                        write_model_view, write_normal_matrix = u.writer("model_view"), u.writer("normal_matrix")
                        write_material = u.writer("material_data")
                    write_model_view(model_view_bytes[64 * first:64 * first + 64])
                    if normals:
                        write_normal_matrix(normal_bytes[36 * first:36 * first + 36])
                    if ids is not None:
                        u.set("object_id", ids[first])
                    if record.material_uniform is not None and (m is not last_material or prog is not last_program):
                        if record.material_uniform == "material_data":
                            write_material(record.material_bytes)
                        else:
                            u.write(record.material_uniform, record.material_bytes)
                        if record.extras:
                            self._material_extras(u, m, variant, render_pass)
                        last_material, last_program = m, prog
                    if gpu.patches:
                        _tessellation_uniforms(u, gpu.tessellation)
                        gpu.draw(prog)
                    else:
                        if record.vao_program is not prog:
                            record.vao, record.vao_program = gpu.vao(prog), prog
                        record.vao.render(gpu.mode, gpu.vertices)
                self.draw_calls += 1
                pacer.tick()
        finally:
            if blending:
                _blending(ctx, fbo, False)
            ctx.wireframe = False
            sizes.reset()
            if bias is not None:
                ctx.polygon_offset = (0.0, 0.0)
            ctx.disable(moderngl.CULL_FACE)
            ctx.front_face = "ccw"

    def _batches_of(self, records: list, cull_back: list, mirrored: list, instancing: bool):
        """:func:`draw_batches` and :meth:`_pooled_layout` of the frame, the same as
        the last frame's where its records (by identity), culling and winding are
        (a scene drawn again: 1000 objects cost a few milliseconds to batch)."""
        multi_draw = self.multi_draw and self.indirect
        key = (tuple(map(id, records)), tuple(cull_back), tuple(mirrored), instancing, multi_draw, self.indirect)
        memo = self._batch_memo.get(key)
        if memo is None or memo[2] != self.pools.generations():  # a pool grown since: its slots moved
            if len(self._batch_memo) >= 16:
                self._batch_memo.clear()
            batches = draw_batches(records, cull_back, mirrored, instancing, multi_draw)
            layout = self._pooled_layout(records, batches)
            memo = self._batch_memo[key] = (batches, layout, self.pools.generations())
        return memo[0], memo[1]

    def _pooled_layout(self, records: list, batches: list):
        """The instanced calls of indexed meshes, drawn by commands from rows
        written once a frame (writing a mesh's instance buffer before each of its
        calls makes llvmpipe wait for the calls before): one call on one mesh is one
        command over its own buffers; a run of objects on different meshes (of one
        :class:`~renderer.gl.mesh_pool.MeshPool`) is one multi-draw call with one
        command per run of consecutive objects on one mesh (its instances, its slot
        in the pool). Returns ({first drawable index: (the pool or the mesh, first
        command, commands)}, the drawables of those calls in order, each one's row
        in its call's material block, the commands), or None where there are none."""
        if not self.indirect:  # each instanced call writes its own rows (and no call has two meshes)
            return None
        instanced = [(record, members, any(records[i].gpu is not record.gpu for i in members))
                     for record, members in batches if record.variant is not None and len(members) > 1
                     and record.pool_key is not None]  # an indexed mesh (a batch of two is instanceable)
        if not instanced:
            return None
        while True:  # every mesh in its pool first: a pool compacted on the way moves the slots before
            generations = self.pools.generations()
            for record, members, mixed in instanced:
                if mixed:
                    pool = self.pools.of(record.gpu)
                    for i in members:
                        pool.slot(records[i].gpu)
            if generations == self.pools.generations():
                break
        calls, member_lists, commands = {}, [], []
        row = 0
        for record, members, mixed in instanced:
            start, j, n = len(commands), 0, len(members)
            member_lists.append(members)
            if not mixed:
                commands.append((record.gpu.vertices, n, 0, 0, row))
                calls[members[0]] = (record.gpu, start, 1)
                row += n
                continue
            pool = self.pools.of(record.gpu)
            while j < n:
                g = records[members[j]].gpu
                k = j + 1
                while k < n and records[members[k]].gpu is g:
                    k += 1
                first_index, count, base_vertex = pool.slot(g)
                commands.append((count, k - j, first_index, base_vertex, row + j))
                j = k
            calls[members[0]] = (pool, start, len(commands) - start)
            row += n
        everyone = np.concatenate([np.asarray(m) for m in member_lists])
        local = np.concatenate([_LOCAL_INDEX[:len(m)] for m in member_lists])
        return calls, everyone, local, np.array(commands, dtype=COMMAND)

    def _write_pooled(self, layout, model_views, normal_matrices, ids) -> dict:
        """The frame's instance rows and commands of its pooled calls, written once
        before the first call. Returns first drawable index -> (pool, first
        command, commands)."""
        if layout is None:
            return {}
        calls, everyone, local, commands = layout
        rows = _instance_rows(everyone, model_views, normal_matrices, ids, local)
        self._pooled.write(rows.tobytes(), commands)
        return calls

    def _instance_materials(self, records: list, batches: list) -> dict[int, int]:
        """Write the materials of every instanced call of the frame into one buffer,
        once, before the first call (writing a buffer between calls would make
        llvmpipe wait for the calls before): each call's block at its own aligned
        offset, with a whole block (MAX_INSTANCES records) of buffer after it, as GL
        wants of a bound range. Returns first drawable index -> offset."""
        instanced = [members for record, members in batches if len(members) > 1 and record.variant is not None
                     and record.instance_row is not None]
        if not instanced:
            return {}
        align = self._uniform_alignment
        offsets, parts, end = {}, [], 0
        for members in instanced:
            offsets[members[0]] = end
            data = b"".join(records[i].instance_row for i in members)
            parts.append(data + bytes(-len(data) % align))
            end += len(parts[-1])
        data = b"".join(parts)
        size = max(end, offsets[instanced[-1][0]] + _INSTANCE_BLOCK_SIZE)
        if self._instance_buffer is None or self._instance_buffer.size < size:
            if self._instance_buffer is not None:
                self._instance_buffer.release()
            self._instance_buffer = self.ctx.buffer(reserve=max(size, 2 * _INSTANCE_BLOCK_SIZE))
        self._instance_buffer.write(data)
        return offsets

    def _records_of(self, render_pass, drawables, gpus, any_spot: bool, light_count: int) -> list["_DrawRecord"]:
        """Each drawable's :class:`_DrawRecord` under ``render_pass``, remembered per
        pass, material and mesh, and made again when the material's :meth:`key` changes: what decides a
        variant and a material's packed data changes rarely between frames, and
        working it out again costs microseconds an object."""
        try:
            memo_key = (type(render_pass), render_pass, getattr(render_pass, "shadows", None) is not None,
                        any_spot, light_count)
            memo = self._record_memo.get(memo_key)
        except TypeError:  # a pass that cannot be hashed: nothing remembered of it
            memo_key, memo = None, {}
        if memo is None:
            if len(self._record_memo) >= 32:
                self._record_memo.clear()
            memo = self._record_memo[memo_key] = {}
        elif len(memo) > 8192:
            memo.clear()
        interned = self._interned_variants
        if len(interned) > 4096:
            interned.clear()
        records = []
        for d, gpu in zip(drawables, gpus):
            m = d.material
            texture, program = getattr(m, "texture", None), getattr(m, "shader", None)
            material_key = m.key()  # the same object while the material is unchanged (KeyedOnChange)
            # what key() names by identity only
            extra = (texture.wrap if texture is not None else None, program.key() if program is not None else None)
            key = (id(m), id(gpu))
            record = memo.get(key)
            if record is None or record.material() is not m or record.gpu is not gpu or record.extra_key != extra \
                    or (record.material_key is not material_key and record.material_key != material_key):
                variant = render_pass.variant(m, gpu, any_spot, light_count)
                if variant is not None:  # one object for equal keys: batching compares them by identity first
                    variant = interned.setdefault(variant, variant)
                packed = render_pass.packed(m, variant, gpu) if variant is not None and hasattr(render_pass, "packed") \
                    else None
                record = memo[key] = _DrawRecord(m, gpu, d.mesh, variant, packed)
                record.material_key, record.extra_key = material_key, extra
            records.append(record)
        return records

    def _material_extras(self, u: "_Uniforms", m, variant, render_pass) -> None:
        """What a material sets beyond its colours: its edges' colour and width, and
        the uniforms of its user program (textures on units 1, 2, ...; those it does
        not set get their values as linked, not another Program's)."""
        if getattr(variant, "edges", False):
            own = getattr(m, "edges", None)  # a material kind without edges of its own takes the pass's
            u.value("edge_color", tuple(own if own is not None else render_pass.edge_color))
            u.value("edge_width", float(getattr(m, "edge_width", 1.0)))
        program = getattr(m, "shader", None)
        if program is None:
            return
        for name, data in self.programs.initial(u.program).items():  # what another Program set, undone
            if name not in program.uniforms and name in program.declared:
                u.write(name, data)
        unit = 1
        for name, value in program.uniforms.items():
            if not isinstance(value, (int, float, tuple)):  # a Texture
                self.textures.get(value).use(unit)
                value, unit = unit, unit + 1
            try:
                u.value(name, value)
            except (moderngl.Error, TypeError, ValueError, struct_error) as exc:
                raise ShaderError(f"uniform {name!r} of program {program.name!r}: cannot set it to {value!r} "
                                  f"({type(exc).__name__}: {exc}); check its type in the shader") from None

    def _uniforms(self, prog: moderngl.Program) -> "_Uniforms":
        u = self._uniform_cache.get(prog.glo)
        if u is None or u.program is not prog:
            u = self._uniform_cache[prog.glo] = _Uniforms(prog)
        return u

    def _bind_samplers(self, u: "_Uniforms", samplers) -> None:
        """A material's textures on units 0, 1, ... in the order its kind gives
        them (a slot without a texture keeps its unit unbound)."""
        for unit, (name, texture) in enumerate(samplers):
            if texture is not None:
                self.textures.get(texture).use(unit)
                u.set(name, unit)

    def draw_background(self, frame, variant) -> None:
        """The frame's environment image behind everything, in the direction of
        each pixel (a triangle over the viewport; no depth test, no depth write)."""
        environment = frame.environment
        prog = self.program(variant)
        u = self._uniforms(prog)
        rotation = np.array(frame.view, dtype=np.float64)
        rotation[:3, 3] = 0.0
        u.write("clip_to_direction", _bytes(np.linalg.inv(frame.projection @ rotation).T))
        u.write("environment_intensity", _bytes(environment.intensity))
        self.textures.get(environment.image).use(0)
        u.set("background_map", 0)
        vao = self._background_vaos.get(prog.glo)
        if vao is None:
            vao = self._background_vaos[prog.glo] = self.ctx.vertex_array(prog, [])
        self.ctx.disable(moderngl.DEPTH_TEST)
        try:
            vao.render(moderngl.TRIANGLES, vertices=3)
        finally:
            self.ctx.enable(moderngl.DEPTH_TEST)

    def release(self) -> None:
        for vao in self._background_vaos.values():
            vao.release()
        self._background_vaos.clear()
        self._pooled.release()
        self.pools.release()
        self.meshes.release()
        self.textures.release()
        if self._owns_programs:
            self.programs.release()
        self._uniform_cache.clear()
        self._variants.clear()
        self._record_memo.clear()
        self._batch_memo.clear()
        self._interned_variants.clear()
        for buffer in (self._light_buffer, self._shadow_buffer, self._instance_buffer):
            if buffer is not None:
                buffer.release()
        self._light_buffer = self._shadow_buffer = self._instance_buffer = None


class _Sizes:
    """Point size, line width and polygon mode per call, set only when they
    change: a point mesh takes its material's ``point_size``, a line mesh or a
    wireframe its ``line_width`` (each clamped to the range the GL supports), and a
    material's ``wireframe`` adds to the pass's."""

    def __init__(self, ctx: moderngl.Context, points: tuple, lines: tuple, wireframe: bool):
        self.ctx, self.points, self.lines = ctx, points, lines
        ctx.point_size = ctx.line_width = self.point_size = self.line_width = 1.0
        ctx.wireframe = self.wireframe = wireframe

    def apply(self, m, gpu, wireframe: bool) -> None:
        if not (wireframe or m.wireframe or self.wireframe or gpu.is_points or gpu.is_lines):
            return  # filled triangles, as the last call: nothing to change
        ctx = self.ctx
        wire = wireframe or m.wireframe
        if wire != self.wireframe:
            ctx.wireframe = self.wireframe = wire
        if gpu.is_points:
            size = min(max(m.point_size, self.points[0]), self.points[1])
            if size != self.point_size:
                ctx.point_size = self.point_size = size
        elif gpu.is_lines or wire:
            width = min(max(m.line_width, self.lines[0]), self.lines[1])
            if width != self.line_width:
                ctx.line_width = self.line_width = width

    def reset(self) -> None:
        if self.point_size != 1.0:
            self.ctx.point_size = 1.0
        if self.line_width != 1.0:
            self.ctx.line_width = 1.0


class _Uniforms:
    """A program's uniforms, looked up once; writes to uniforms the program does not
    have (optimized out, or not in this variant) are skipped."""

    def __init__(self, program: moderngl.Program):
        self.program = program
        self._members: dict = {}
        self._writers: dict = {}

    def writer(self, name: str):
        """A function of bytes that does what ``write(name, data)`` does, looked up
        once: for the uniforms written for every object drawn."""
        w = self._writers.get(name)
        if w is None:
            member = self._get(name)
            if member is None:
                w = _ignore
            else:
                size = member.array_length * member.dimension * 4
                w = (lambda data, write=member.write, size=size: write(data[:size]))
            w = self._writers[name] = w
        return w

    def _get(self, name: str):
        try:
            return self._members[name]
        except KeyError:
            member = self._members[name] = self.program.get(name, None)
            return member

    def write(self, name: str, data: bytes) -> None:
        member = self._get(name)
        if member is not None:
            # A uniform array whose tail no code reads is shortened by the compiler
            # (an unlit program reads only the first vec4s of material_data).
            size = member.array_length * member.dimension * 4
            member.write(data if len(data) <= size else data[:size])

    def set(self, name: str, value: int) -> None:
        member = self._get(name)
        if member is not None:
            member.value = value

    def bind_block(self, name: str, binding: int) -> None:
        member = self._get(name)
        if member is not None and member.binding != binding:
            member.binding = binding

    def value(self, name: str, value) -> None:
        """Set a uniform of any type (a float, an int, a tuple for vectors and matrices)."""
        member = self._get(name)
        if member is not None:
            if isinstance(value, tuple) and member.dimension == 1 and len(value) == 1:
                value = value[0]
            member.value = value


#: Patch edges are split so that each segment spans about this many pixels ("auto").
TESS_PIXELS_PER_SEGMENT = 8.0


def _tessellation_uniforms(u: "_Uniforms", level) -> None:
    """shaders/bezier.tesc: a fixed level, or 0 for a level per edge from its length in pixels."""
    u.value("tess_level", 0.0 if level == "auto" else float(level))
    u.value("tess_max_level", float(MAX_TESSELLATION))
    u.value("tess_pixels", TESS_PIXELS_PER_SEGMENT)


ENVIRONMENT_UNIT = len(PbrMaterial.TEXTURES)  # after the material's maps
SHADOW_UNIT = ENVIRONMENT_UNIT + 1  # the shadow atlas


def _environment_uniforms(u: "_Uniforms", view: np.ndarray, environment) -> None:
    """shaders/include/pbr.glsl's environment: the prefiltered chain, the
    irradiance coefficients, the eye-to-world rotation."""
    u.set("environment_map", ENVIRONMENT_UNIT)
    u.write("environment_sh", _bytes(environment.sh))
    u.write("environment_levels", _bytes(len(environment.texture.levels)))
    u.write("environment_intensity", _bytes(environment.intensity))
    u.write("eye_to_world", _bytes(np.linalg.inv(np.asarray(view, np.float64)[:3, :3]).T))  # column-major


def _blending(ctx: moderngl.Context, fbo, on: bool) -> None:
    """Blending of premultiplied colour (the colour and the alpha channel both
    ONE, ONE_MINUS_SRC_ALPHA, so alpha accumulates coverage) without depth writes,
    for blended materials; or back to opaque drawing."""
    if on:
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
    else:
        ctx.disable(moderngl.BLEND)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
    if fbo is not None:
        fbo.depth_mask = not on


def _ignore(data) -> None:
    pass


def _bytes(value) -> bytes:
    return np.ascontiguousarray(value, dtype=_F4).tobytes()


def _once_a_frame(frame, name: str, compute):
    """What every pass of ``frame`` shares, computed by the first that needs it and kept
    in the frame's ``cache`` (render/frame.py's Frame.cache; a frame without one
    computes it each time)."""
    cache = getattr(frame, "cache", None)
    if cache is None:
        return compute()
    if name not in cache:
        cache[name] = compute()
    return cache[name]


def _rows(matrices: np.ndarray) -> tuple[np.ndarray, bytes]:
    """Column-major float32 rows of ``matrices`` (see :func:`_column_major`) and their bytes."""
    rows = _column_major(matrices)
    return rows, rows.tobytes()


def _column_major(matrices: np.ndarray) -> np.ndarray:
    """(N, k, k) matrices as (N, k*k) float32 rows in GL's column-major order."""
    n, k = matrices.shape[0], matrices.shape[1]
    return np.ascontiguousarray(matrices.transpose(0, 2, 1), dtype=_F4).reshape(n, k * k)


def _normal_matrices(model_views: np.ndarray) -> np.ndarray:
    """The inverse transpose of each model-view's upper 3x3, in one batch."""
    upper = model_views[:, :3, :3]
    try:
        return np.linalg.inv(upper).transpose(0, 2, 1)
    except np.linalg.LinAlgError:  # a singular one among them: take each alone
        return np.array([_normal_matrix(a) for a in upper])


def _instance_rows(members, model_views: np.ndarray, normal_matrices: np.ndarray | None, ids,
                   local: np.ndarray | None = None) -> np.ndarray:
    """The per-instance rows of ``members`` in :data:`INSTANCE_LAYOUTS`' order:
    model-view, normal matrix (where given), object id (where ``ids``) and the
    instance's number in its call (``local``; by default 0, 1, ...), the ints as
    float32 bits."""
    columns = [model_views[members]]
    if normal_matrices is not None:
        columns.append(normal_matrices[members])
    if ids is not None:
        columns.append(np.array([ids[i] for i in members], np.int32).view(_F4)[:, None])
    columns.append(_LOCAL_INDEX[:len(members)] if local is None else local)
    return np.ascontiguousarray(np.hstack(columns), dtype=_F4)


def draw_batches(records: list, cull_back: list, mirrored: list, instancing: bool,
                 multi_draw: bool = True) -> list[tuple[object, list[int]]]:
    """The draw calls: ``(record, drawable indices)`` per call, in the scene's order.

    With ``instancing``, a run of consecutive objects drawn alike (the same variant,
    texture, mesh, culling and winding, point size, line width and wireframe: see
    :attr:`_DrawRecord.batch_key`) is one instanced call of up to MAX_INSTANCES
    objects; with ``multi_draw`` too, such a run may go from mesh to mesh where the
    meshes share a pool (:attr:`_DrawRecord.pool_key`: the same attributes and
    primitive mode, indexed), drawn by one multi-draw-indirect call. Only consecutive
    ones: drawing in another order (sorted by program, or nearest first) changes
    which of two coplanar surfaces wins the depth test, and the course's scenes have
    such surfaces (it changed 430 pixels of demo.txt), so the scene's order is kept."""
    batches: list[tuple[object, list[int]]] = []
    last = last_pooled = None
    for i, record in enumerate(records):
        key = (record.batch_key, cull_back[i], mirrored[i])
        pooled = (record.pool_key, cull_back[i], mirrored[i]) if multi_draw and record.pool_key is not None else None
        if instancing and record.instanceable and (key == last or (pooled is not None and pooled == last_pooled)) \
                and len(batches[-1][1]) < MAX_INSTANCES:
            batches[-1][1].append(i)
        else:
            batches.append((record, [i]))
        last, last_pooled = key, pooled
    return batches


class _DrawRecord:
    """What one pass needs to draw one material on one mesh, worked out once and
    kept while neither changes: the variant key and its programs (one object at a
    time, and instanced), the material as its kind packs it (``packed``: the
    uniform and its bytes, the row of the instanced block, the texture slots), and
    what decides whether consecutive objects are drawn in one call."""

    __slots__ = ("material", "gpu", "variant", "program", "instanced_program", "samplers", "instanceable",
                 "batch_key", "pool_key", "material_key", "extra_key", "material_uniform", "material_bytes", "instance_row", "extras", "vao", "vao_program")

    def __init__(self, material, gpu, mesh, variant, packed=None):
        # The material only weakly: a memory of how to draw it keeps neither it nor its textures alive.
        self.material, self.gpu, self.variant = weakref.ref(material), gpu, variant
        self.program = self.instanced_program = None
        self.vao = self.vao_program = None  # the mesh's vertex array for ``program`` (one object a call)
        # uniforms beyond the colours (see SceneDrawer._material_extras)
        self.extras = bool(getattr(variant, "edges", False) or getattr(material, "shader", None) is not None)
        self.instanceable = getattr(variant, "instanceable", True)
        if packed is None:
            self.material_uniform, self.material_bytes, self.instance_row, self.samplers = None, b"", None, ()
        else:
            self.material_uniform, self.material_bytes = packed.uniform, packed.data
            self.instance_row, self.samplers = packed.instance_row, packed.samplers
        textures = tuple(id(t) for _, t in self.samplers)
        self.batch_key = (variant, textures, id(mesh), material.point_size, material.line_width, material.wireframe)
        # what objects on other meshes share to be drawn in the same call, from one pool (None: never)
        signature = pool_signature(gpu) if self.instanceable else None
        self.pool_key = None if signature is None else (variant, textures, signature, material.point_size,
                                                        material.line_width, material.wireframe)


def _normal_matrix(upper: np.ndarray) -> np.ndarray:
    try:
        return transforms.normal_matrix(upper)
    except ValueError:
        return np.linalg.pinv(upper).T
