"""The floor: a minimal hand-written moderngl program doing the same work as our
renderer, against which its overhead is measured.

One EGL standalone context, one program with the course's Blinn-Phong equation
(what ``shaders/include/lighting.glsl`` computes for ``illumination blinn-phong`` and
Phong shading, point and directional lights; same light count), RGBA8 colour + depth
renderbuffers (multisampled, then resolved with ``ctx.copy_framebuffer`` when
``samples > 1``), read back to numpy (H, W, 4) uint8, top row first: the same output
contract as ``OffscreenRenderer.render``. Per frame it does what any program must:
clear, upload the camera-dependent uniforms (model-view and normal matrices, computed
for all objects at once with numpy, lights in eye space), one draw per object with
back faces culled for closed meshes (as any careful program for opaque closed
meshes does), resolve, read back. What does not change between frames (materials,
VAOs, one per distinct mesh) is prepared once.

It depends on numpy and moderngl only (and PIL for :func:`save_png`), so that a
one-shot process (W5's floor) pays for nothing else.
"""

from __future__ import annotations

import pickle
import struct

import moderngl
import numpy as np

VERTEX = """
#version 330 core
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
#ifdef TEXTURED
layout(location = 2) in vec2 in_texcoord;
out vec2 v_texcoord;
#endif
uniform mat4 model_view;
uniform mat4 projection;
uniform mat3 normal_matrix;
out vec3 v_position;
out vec3 v_normal;
void main() {
    vec4 eye = model_view * vec4(in_position, 1.0);
    v_position = eye.xyz / eye.w;
    v_normal = normal_matrix * in_normal;
#ifdef TEXTURED
    v_texcoord = in_texcoord;
#endif
    gl_Position = projection * eye;
}
"""

FRAGMENT = """
#version 330 core
uniform int num_lights;
uniform vec4 light_position[NUM_LIGHTS];
uniform vec3 light_color[NUM_LIGHTS];
uniform vec3 light_attenuation[NUM_LIGHTS];
uniform vec3 material_ambient;
uniform vec3 material_diffuse;
uniform vec3 material_specular;
uniform vec3 material_emission;
uniform float material_shininess;
in vec3 v_position;
in vec3 v_normal;
#ifdef TEXTURED
in vec2 v_texcoord;
uniform bool use_texture;
uniform sampler2D diffuse_texture;
#endif
out vec4 frag_color;
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(-v_position);
    vec3 diffuse_sum = vec3(0.0);
    vec3 specular_sum = vec3(0.0);
    for (int i = 0; i < num_lights; ++i) {
        vec4 lp = light_position[i];
        vec3 L;
        float attenuation = 1.0;
        if (lp.w == 0.0) {
            L = normalize(lp.xyz);
        } else {
            vec3 to_light = lp.xyz - v_position;
            float d = length(to_light);
            L = to_light / d;
            vec3 k = light_attenuation[i];
            attenuation = 1.0 / (k.x + k.y * d + k.z * d * d);
        }
        vec3 H = normalize(L + V);
        float n_dot_l = max(dot(N, L), 0.0);
        float n_dot_h = max(dot(N, H), 0.0);
        float spec = (material_shininess == 0.0) ? 1.0 : pow(n_dot_h, material_shininess);
        vec3 radiance = attenuation * light_color[i];
        diffuse_sum += radiance * material_diffuse * n_dot_l;
        specular_sum += radiance * material_specular * spec;
    }
    vec3 primary = material_ambient + material_emission + diffuse_sum;
#ifdef TEXTURED
    // As our renderer (and GL_SEPARATE_SPECULAR_COLOR): the texture modulates
    // ambient + emission + diffuse; the specular is added after.
    if (use_texture) primary *= texture(diffuse_texture, v_texcoord).rgb;
#endif
    frag_color = vec4(primary + specular_sum, 1.0);
}
"""


def perspective(fovy, aspect, near, far):
    f = 1.0 / np.tan(np.radians(fovy) / 2.0)
    return np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]])


def scene_arrays(spec) -> dict:
    """Plain arrays (numpy, floats, tuples) for a workloads.Spec: what the floor and
    pyrender get, picklable for one-shot processes."""
    return {
        "objects": [{
            "positions": np.ascontiguousarray(o.mesh.positions, np.float32),
            "normals": np.ascontiguousarray(o.mesh.normals, np.float32),
            "texcoords": None if o.mesh.texcoords is None else np.ascontiguousarray(o.mesh.texcoords, np.float32),
            "indices": None if o.mesh.indices is None else np.ascontiguousarray(o.mesh.indices, np.uint32),
            "model": np.asarray(o.model, np.float64),
            "ambient": tuple(o.ambient), "diffuse": tuple(o.diffuse), "specular": tuple(o.specular),
            "emission": tuple(o.emission), "shininess": float(o.shininess), "texture": o.texture,
            "closed": bool(o.closed), "mesh_key": id(o.mesh),
        } for o in spec.objects],
        "lights": [{"position": tuple(l.position), "color": tuple(l.color), "attenuation": tuple(l.attenuation),
                    "directional": bool(l.directional)} for l in spec.lights],
        "view": np.asarray(spec.view, np.float64), "fovy": spec.fovy, "near": spec.near, "far": spec.far,
        "background": tuple(spec.background),
    }


def save_arrays(path, arrays: dict) -> None:
    with open(path, "wb") as f:
        pickle.dump(arrays, f, protocol=pickle.HIGHEST_PROTOCOL)


def load_arrays(path) -> dict:
    with open(path, "rb") as f:
        return pickle.load(f)


class FloorRenderer:
    """Renders one scene (from :func:`scene_arrays`) at one size, as bare as it gets."""

    def __init__(self, arrays: dict, width: int, height: int, samples: int = 4):
        self.width, self.height, self.samples = width, height, samples
        ctx = self.ctx = moderngl.create_standalone_context(backend="egl", require=330)
        objects = arrays["objects"]
        textured = any(o["texture"] is not None for o in objects)
        n_lights = len(arrays["lights"])
        defines = f"#define NUM_LIGHTS {max(n_lights, 1)}\n" + ("#define TEXTURED\n" if textured else "")
        vs = VERTEX.replace("#version 330 core\n", "#version 330 core\n" + defines, 1)
        fs = FRAGMENT.replace("#version 330 core\n", "#version 330 core\n" + defines, 1)
        prog = self.prog = ctx.program(vertex_shader=vs, fragment_shader=fs)
        self.u_mv = prog["model_view"]
        self.u_nm = prog["normal_matrix"]
        self.u_proj = prog["projection"]
        self.u_amb, self.u_dif = prog["material_ambient"], prog["material_diffuse"]
        self.u_spe, self.u_emi = prog["material_specular"], prog["material_emission"]
        self.u_shi = prog["material_shininess"]
        self.u_tex = prog["use_texture"] if textured else None
        if textured:
            prog["diffuse_texture"].value = 0

        self.draws = []  # (vao, texture, closed, ambient, diffuse, specular, emission, shininess) bytes
        self.textures = []
        vaos = {}  # objects sharing a mesh share its buffers and vertex array
        for o in objects:
            key = o.get("mesh_key", id(o))
            if key in vaos and o["texture"] is None:
                f3 = lambda v: struct.pack("3f", *v)
                self.draws.append((vaos[key], None, o.get("closed", True), f3(o["ambient"]), f3(o["diffuse"]),
                                   f3(o["specular"]), f3(o["emission"]), struct.pack("f", o["shininess"])))
                continue
            content = [(ctx.buffer(o["positions"]), "3f", "in_position"), (ctx.buffer(o["normals"]), "3f", "in_normal")]
            tex = None
            if textured and o["texture"] is not None:
                content.append((ctx.buffer(o["texcoords"]), "2f", "in_texcoord"))
                img = np.ascontiguousarray(o["texture"][::-1])  # GL's row 0 is the bottom
                tex = ctx.texture((img.shape[1], img.shape[0]), 4, img)
                tex.build_mipmaps()
                tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
                tex.repeat_x = tex.repeat_y = True
                self.textures.append(tex)
            ibo = ctx.buffer(o["indices"]) if o["indices"] is not None else None
            vao = vaos[key] = ctx.vertex_array(prog, content, index_buffer=ibo, index_element_size=4)
            f3 = lambda v: struct.pack("3f", *v)
            self.draws.append((vao, tex, o.get("closed", True), f3(o["ambient"]), f3(o["diffuse"]),
                               f3(o["specular"]), f3(o["emission"]), struct.pack("f", o["shininess"])))
        self.models = np.stack([o["model"] for o in objects])
        self.lights = arrays["lights"]
        self.view = arrays["view"]
        self.background = arrays["background"]
        self.u_proj.write(perspective(arrays["fovy"], width / height, arrays["near"], arrays["far"]).T.astype("f4", order="C"))
        prog["num_lights"].value = n_lights

        ms = samples if samples > 1 else 0
        self.color_rb = ctx.renderbuffer((width, height), components=4, samples=ms)
        self.depth_rb = ctx.depth_renderbuffer((width, height), samples=ms)
        self.fbo = ctx.framebuffer(color_attachments=[self.color_rb], depth_attachment=self.depth_rb)
        if ms:
            self.resolve_rb = ctx.renderbuffer((width, height), components=4)
            self.read_fbo = ctx.framebuffer(color_attachments=[self.resolve_rb])
        else:
            self.read_fbo = self.fbo

    def render(self, view: np.ndarray | None = None) -> np.ndarray:
        with self.ctx:  # current for this thread (as OffscreenRenderer.render makes it)
            return self._render(view)

    def _render(self, view: np.ndarray | None) -> np.ndarray:
        ctx, prog = self.ctx, self.prog
        view = self.view if view is None else view
        self.fbo.use()
        ctx.viewport = (0, 0, self.width, self.height)
        ctx.enable(moderngl.DEPTH_TEST)
        r, g, b = self.background
        self.fbo.clear(r, g, b, 1.0, depth=1.0)

        # Lights to eye space (the positions depend on the view).
        n = len(self.lights)
        if n:
            pos = np.empty((n, 4), np.float32)
            for i, l in enumerate(self.lights):
                if l["directional"]:
                    pos[i, :3] = view[:3, :3] @ np.asarray(l["position"])
                    pos[i, 3] = 0.0
                else:
                    h = view @ np.array([*l["position"], 1.0])
                    pos[i] = (*(h[:3] / h[3]), 1.0)
            prog["light_position"].write(pos)
            prog["light_color"].write(np.array([l["color"] for l in self.lights], np.float32))
            prog["light_attenuation"].write(np.array([l["attenuation"] for l in self.lights], np.float32))

        # Model-view and normal matrices of every object at once, column-major for GL.
        mv = view @ self.models                                        # (N, 4, 4)
        mv_bytes = np.ascontiguousarray(mv.transpose(0, 2, 1), np.float32)
        # GL wants normal_matrix = inverse(mv3)^T column-major, i.e. inverse(mv3) row-major.
        nm_bytes = np.ascontiguousarray(np.linalg.inv(mv[:, :3, :3]), np.float32)
        u_mv, u_nm = self.u_mv, self.u_nm
        u_amb, u_dif, u_spe, u_emi, u_shi, u_tex = self.u_amb, self.u_dif, self.u_spe, self.u_emi, self.u_shi, self.u_tex
        culling = False
        ctx.disable(moderngl.CULL_FACE)
        for i, (vao, tex, closed, amb, dif, spe, emi, shi) in enumerate(self.draws):
            if closed != culling:  # back faces of closed meshes are never seen: skip them
                (ctx.enable if closed else ctx.disable)(moderngl.CULL_FACE)
                culling = closed
            u_mv.write(mv_bytes[i])
            u_nm.write(nm_bytes[i])
            u_amb.write(amb)
            u_dif.write(dif)
            u_spe.write(spe)
            u_emi.write(emi)
            u_shi.write(shi)
            if u_tex is not None:
                u_tex.value = tex is not None
                if tex is not None:
                    tex.use(0)
            vao.render(moderngl.TRIANGLES)

        if self.read_fbo is not self.fbo:
            ctx.copy_framebuffer(self.read_fbo, self.fbo)
        data = self.read_fbo.read(components=4, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(self.height, self.width, 4)[::-1].copy()

    def release(self) -> None:
        self.ctx.release()


def save_png(path, image, compress_level: int = 6) -> None:
    from PIL import Image

    Image.fromarray(image).save(path, format="PNG", compress_level=compress_level)


if __name__ == "__main__":
    # One-shot (W5's floor): python floor.py ARRAYS.pkl OUT.png WIDTH HEIGHT SAMPLES
    import sys

    arrays_path, out, w, h, s = sys.argv[1:6]
    r = FloorRenderer(load_arrays(arrays_path), int(w), int(h), int(s))
    save_png(out, r.render())
    r.release()
