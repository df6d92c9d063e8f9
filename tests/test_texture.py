"""Texture mapping against independent expectations: where texels land, the filters'
formulas, the OpenGL specification's mipmap level selection, wrap modes and
modulation with lighting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from renderer import Camera, DirectionalLight, Material, Mesh, Scene, Texture, checkerboard, shapes, transforms as T
from renderer.errors import SceneError, SizeError
from renderer.scene.texture import TextureError

W = H = 64
UNLIT = dict(ambient=(1, 1, 1), diffuse=(0, 0, 0))  # colour = texel exactly


def camera():
    return Camera.orthographic(1, 1, near=0.1, far=10).look_at((0, 0, 3), (0, 0, 0), (0, 1, 0))


def textured_quad(texture, uv_scale=(1, 1), texcoords=None, **material):
    scene = Scene()
    mesh = shapes.plane(2, 2)  # fills the view; u, v run 0..1 from the bottom-left
    if texcoords is not None:
        mesh = Mesh(mesh.positions, mesh.normals, texcoords, indices=mesh.indices)
    scene.add(mesh, material=Material(texture=texture, uv_scale=uv_scale, **(material or UNLIT)))
    return scene


@pytest.mark.parametrize("th,tw", [(4, 4), (3, 5)])  # not only powers of two
def test_a_texel_lands_on_the_pixel_the_coordinates_say(make_renderer, th, tw):
    rng = np.random.default_rng(3)
    image = rng.integers(0, 256, (th, tw, 3), dtype=np.uint8)  # top row first, as files are
    out = make_renderer(W, H).render(textured_quad(Texture(image, filter="nearest")), camera())
    for row in range(H):
        for col in range(W):
            u, v = (col + 0.5) / W, 1 - (row + 0.5) / H
            if min(abs(u * tw - round(u * tw)), abs(v * th - round(v * th))) < 0.02:
                continue  # a pixel centre on a texel boundary could go either way
            texel = image[th - 1 - int(v * th), int(u * tw)]  # v = 0 is the image's bottom row
            assert tuple(out[row, col, :3]) == tuple(texel)


def test_nearest_versus_linear_at_a_known_magnification(make_renderer):
    image = np.array([[[0, 0, 0], [255, 255, 255]]], np.uint8)  # 2x1: black | white
    r = make_renderer(W, H)
    nearest = r.render(textured_quad(Texture(image, filter="nearest", wrap="clamp-to-edge")), camera())[32, :, 0]
    linear = r.render(textured_quad(Texture(image, filter="linear", wrap="clamp-to-edge")), camera())[32, :, 0]
    for col in range(W):
        u = (col + 0.5) / W
        assert nearest[col] == (255 if u >= 0.5 else 0)
        # texel space s = 2u - 0.5 between the two texel centres, clamped at the edges
        expected = 255 * min(max(2 * u - 0.5, 0.0), 1.0)
        assert abs(int(linear[col]) - expected) <= 2


LEVEL_COLOURS = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 0), (0, 255, 255), (255, 0, 255), (255, 255, 255)]


def level_texture(filter="nearest-mipmap"):
    size = 64
    base = np.full((size, size, 3), LEVEL_COLOURS[0], np.uint8)
    levels = []
    for i in range(1, 7):
        size //= 2
        levels.append(np.full((size, size, 3), LEVEL_COLOURS[i], np.uint8))
    return Texture(base, levels=levels, filter=filter)


def spec_level(lam: float) -> int:
    """OpenGL 4.6 section 8.14.3: the level NEAREST_MIPMAP_NEAREST chooses."""
    return 0 if lam <= 0.5 else math.ceil(lam + 0.5) - 1


@pytest.mark.parametrize("ratio", [1.2, 1.8, 2.5, 3.2, 5.0, 6.5, 12.0])
def test_mipmap_level_follows_the_specifications_lod_formula(make_renderer, ratio):
    # A 64x64 texture repeated `ratio` times over a 64x64-pixel quad: `ratio` texels per
    # pixel along both axes, so the scale factor is rho = ratio and lambda = log2(rho).
    out = make_renderer(W, H).render(textured_quad(level_texture(), uv_scale=(ratio, ratio)), camera())
    level = spec_level(math.log2(ratio))
    colours = {tuple(c) for c in out[4:-4, 4:-4, :3].reshape(-1, 3)}
    assert colours == {LEVEL_COLOURS[level]}


def gl_lod(ctx, ratio: float, size: int = 64):
    """The level of detail lambda that this GL computes at the centre of a
    ``size`` x ``size`` viewport covered by a ``size``-texel texture repeated
    ``ratio`` times (as textured_quad draws it), asked of the GL itself with GLSL's
    textureQueryLod; None where the GL has no textureQueryLod (GLSL 4.00 or
    ARB_texture_query_lod)."""
    import struct

    import moderngl

    if ctx.version_code < 400 and "GL_ARB_texture_query_lod" not in ctx.extensions:
        return None
    with ctx:
        prog = ctx.program(
            vertex_shader="#version 400\nin vec2 pos; out vec2 uv; uniform float ratio;\n"
                          "void main() { uv = (pos * 0.5 + 0.5) * ratio; gl_Position = vec4(pos, 0.0, 1.0); }",
            fragment_shader="#version 400\nin vec2 uv; uniform sampler2D tex; out vec4 c;\n"
                            "void main() { c = vec4(textureQueryLod(tex, uv), 0.0, 1.0); }")
        tex = ctx.texture((size, size), 3)
        tex.build_mipmaps()
        tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        tex.use(0)
        prog["ratio"].value = ratio
        vbo = ctx.buffer(struct.pack("8f", -1, -1, 1, -1, -1, 1, 1, 1))
        vao = ctx.vertex_array(prog, [(vbo, "2f", "pos")])
        target = ctx.renderbuffer((size, size), 4, dtype="f4")
        fbo = ctx.framebuffer([target])
        fbo.use()
        fbo.clear()
        vao.render(moderngl.TRIANGLE_STRIP)
        lod = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(size, size, 4)[size // 2, size // 2, 1]
        for obj in (vao, vbo, fbo, target, tex, prog):
            obj.release()
    return float(lod)


def test_trilinear_blends_the_two_nearest_levels(make_renderer):
    """The blend of levels floor(lambda) and floor(lambda) + 1 by the fraction of
    lambda (OpenGL 4.6, 8.14.3). The specification lets an implementation
    approximate lambda (llvmpipe's log2 gives 1.2071 for 1.25), so lambda is asked
    of the GL (textureQueryLod) and the blend expected from it: within 2 levels, for
    8-bit rounding and a blend weight quantized to 1/256. Rules out mipmaps not
    blended between levels (nearest-level selection gives pure level 1 here), wrong
    level contents, or a LOD bias."""
    r = make_renderer(W, H)
    ratio = 2 ** 1.25  # lambda = 1.25: a quarter of the way from level 1 to level 2
    out = r.render(textured_quad(level_texture("trilinear"), uv_scale=(ratio, ratio)), camera())
    lam = gl_lod(r.ctx, ratio)
    if lam is None:  # no way to ask: the spec's range only (rho between r and 2r), levels 1 to 3
        assert out[32, 32, 0] == 0 and out[32, 32, 1:3].astype(int).sum() >= 200
        return
    # the spec's range for lambda, widened by the largest error of a piecewise-linear log2 (0.086)
    assert math.log2(ratio) - 0.09 <= lam <= math.log2(2 * ratio)
    level = math.floor(lam)
    frac = lam - level
    expected = (1 - frac) * np.array(LEVEL_COLOURS[level]) + frac * np.array(LEVEL_COLOURS[level + 1])
    assert np.abs(out[32, 32, :3] - expected).max() <= 2, (lam, out[32, 32, :3], expected)


def high_pass_energy(image: np.ndarray) -> float:
    g = image[:, :, :3].astype(float).mean(axis=2)
    lap = 4 * g[1:-1, 1:-1] - g[:-2, 1:-1] - g[2:, 1:-1] - g[1:-1, :-2] - g[1:-1, 2:]
    return float(lap.var())


def receding_floor(filter, size=(200, 150)):
    from renderer.render.offscreen import OffscreenRenderer

    scene = Scene(background=(0.5, 0.5, 0.5))
    tex = Texture(checkerboard(256, 16), filter=filter)
    scene.add(shapes.plane(200, 200), material=Material(texture=tex, uv_scale=(40, 40), **UNLIT),
              matrix=T.rotate((1, 0, 0), -90))
    cam = Camera.perspective(50, near=0.1, far=200).look_at((0, 1, 0), (0, 1, -10), (0, 1, 0))
    with OffscreenRenderer(*size, samples=1) as r:
        return r.render(scene, cam)


def test_a_receding_checkerboard_has_far_less_high_frequency_energy_with_mipmaps(gl_available):
    nearest = receding_floor("nearest")
    trilinear = receding_floor("trilinear")
    # the far half of the floor: the rows just below the horizon (at the image's middle)
    far = slice(77, 100)
    e_nearest = high_pass_energy(nearest[far])
    e_trilinear = high_pass_energy(trilinear[far])
    assert e_trilinear < 0.1 * e_nearest, (e_nearest, e_trilinear)
    # near the camera both show the same crisp checks
    near = slice(130, 150)
    # (isotropic mipmapping blurs a floor seen at a grazing angle somewhat even here)
    assert high_pass_energy(trilinear[near]) > 0.15 * high_pass_energy(nearest[near])


def gl_texture_anisotropy(renderer, texture) -> float | None:
    """GL_TEXTURE_MAX_ANISOTROPY of ``texture``'s GL texture, asked of the GL
    (glGetTexParameterfv, through EGL; None on another backend)."""
    import ctypes

    if renderer.backend != "egl":
        return None
    egl = ctypes.CDLL("libEGL.so.1")
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    get = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.POINTER(ctypes.c_float))(
        egl.eglGetProcAddress(b"glGetTexParameterfv"))
    GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY = 0x0DE1, 0x84FE
    gpu = renderer._frames.drawer.textures.get(texture)
    value = ctypes.c_float(-1.0)
    with renderer.ctx:
        gpu.texture.use(0)
        get(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY, ctypes.byref(value))
    return value.value


def test_anisotropic_filtering_is_set_up_to_the_gl_maximum(make_renderer):
    """Up to the GL's GL_MAX_TEXTURE_MAX_ANISOTROPY (a capability: 16 on llvmpipe,
    1 where the GL has no anisotropic filtering), and where that is above 1 the far
    floor keeps more contrast than trilinear filtering gives. Rules out anisotropic
    filtering that is trilinear in fact (the same image, contrast ratio exactly 1)."""
    r = make_renderer(16, 16)
    tex = Texture(checkerboard(64, 8), filter="anisotropic")
    r.render(textured_quad(tex), camera())
    with r.ctx:
        most = r.ctx.max_anisotropy
        assert r._frames.drawer.textures.get(tex).texture.anisotropy == most >= 1
    asked = gl_texture_anisotropy(r, tex)
    assert asked is None or asked == most
    aniso = receding_floor("anisotropic")[80:100].astype(float)
    tri = receding_floor("trilinear")[80:100].astype(float)
    if most == 1:
        np.testing.assert_array_equal(aniso, tri)
        return
    # Measured 53.5 / 50.1 = 1.068 on llvmpipe (Mesa 22.3, which filters
    # anisotropically only a little; GPUs keep far more); an implementation that
    # ignores the setting gives exactly 1.
    assert aniso.std() >= 1.02 * tri.std(), (aniso.std(), tri.std())


@pytest.mark.parametrize("wrap,expected", [
    # u = -0.75, -0.25, 0.25, 1.25, 1.75 on a red|green 2x1 texture
    ("repeat", ["R", "G", "R", "R", "G"]),
    ("mirrored-repeat", ["G", "R", "R", "G", "R"]),
    ("clamp-to-edge", ["R", "R", "R", "G", "G"]),
])
def test_wrap_modes_outside_0_to_1(make_renderer, wrap, expected):
    image = np.array([[[255, 0, 0], [0, 255, 0]]], np.uint8)
    # u runs from -1 to 2 across the quad (x = -1..1), v = 0.5
    uv = np.array([[-1, 0.5], [2, 0.5], [-1, 0.5], [2, 0.5]], float)
    scene = textured_quad(Texture(image, filter="nearest", wrap=wrap), texcoords=uv)
    out = make_renderer(W, H).render(scene, camera())
    for u, want in zip([-0.75, -0.25, 0.25, 1.25, 1.75], expected):
        col = int((u + 1) / 3 * W)
        got = "R" if out[32, col, 0] > 128 else "G"
        assert got == want, f"u={u}"


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_texture_modulates_ambient_emission_diffuse_and_specular_is_added(make_renderer, shading):
    """colour = (A + E + D N.L) * texel + S (N.H)^s, with each term alone in its own
    channel so that each is told apart by far more than the tolerance: with the
    texel (0.2, 0.4, 0.6), ambient in red, emission in green, diffuse in blue and a
    white specular, the right colour is (0.4, 0.5, 0.6). Not modulating the ambient
    gives red 0.8 (+102 levels), the emission green 0.8 (+77), the diffuse blue 0.8
    (+51); modulating the specular gives (0.16, 0.32, 0.48) (-61 at least). With
    shininess 0 the specular is S wherever N.H > 0, whatever the shading (OpenGL's
    pow(x, 0) = 1), so the expectation is exact up to the texel's and the output's
    8-bit rounding: the tolerance is 1.5 levels."""
    t = np.array([0.2, 0.4, 0.6])
    image = np.full((2, 2, 3), np.round(t * 255), np.uint8)
    mat = dict(ambient=(0.5, 0.0, 0.0), emission=(0.0, 0.5, 0.0), diffuse=(0.0, 0.0, 0.5), specular=(0.3, 0.3, 0.3),
               shininess=0)
    scene = textured_quad(Texture(image, filter="nearest"), **mat)
    scene.nodes[0].material.shading = shading
    scene.add(DirectionalLight((0, 0, 1), (1, 1, 1)))
    out = make_renderer(W, H).render(scene, camera()).astype(float) / 255
    texel = np.round(t * 255) / 255  # N.L = 1 everywhere
    expected = np.array([0.5, 0.5, 0.5]) * texel + 0.3
    assert out[31, 31, :3] == pytest.approx(expected, abs=1.5 / 255)


def test_srgb_textures_are_decoded_before_lighting(make_renderer):
    r = make_renderer(8, 8)
    image = np.full((2, 2, 3), 188, np.uint8)  # sRGB 188 is linear 0.5029
    linear = r.render(textured_quad(Texture(image, filter="nearest")), camera())[4, 4, 0]
    decoded = r.render(textured_quad(Texture(image, filter="nearest", srgb=True)), camera())[4, 4, 0]
    assert linear == 188
    assert decoded == round(255 * ((188 / 255 + 0.055) / 1.055) ** 2.4)


def test_a_texture_is_uploaded_once_and_shared(make_renderer):
    r = make_renderer(16, 16)
    tex = Texture(checkerboard(32, 4))
    scene = Scene()
    scene.add(shapes.plane(1, 1), material=Material(texture=tex, **UNLIT))
    scene.add(shapes.plane(1, 1), material=Material(texture=tex, ambient=(0.5, 0.5, 0.5)), matrix=T.translate(0.5, 0, 0))
    for _ in range(3):
        r.render(scene, camera())
    assert r._frames.drawer.textures.uploads == 1


def test_an_image_larger_than_the_gl_allows_is_refused_or_downscaled(make_renderer):
    r = make_renderer(16, 16)
    r.limits["max_texture_size"] = 32  # as if the GL allowed only 32x32
    big = checkerboard(64, 2)
    with pytest.raises(SizeError, match="GL_MAX_TEXTURE_SIZE"):
        r.render(textured_quad(Texture(big, filter="nearest")), camera())
    out = r.render(textured_quad(Texture(big, filter="nearest", downscale=True)), camera())
    assert tuple(out[12, 3, :3]) == (255, 255, 255) and tuple(out[3, 3, :3]) == (26, 26, 26)


def test_checkerboard_has_color_a_at_the_bottom_left():
    board = checkerboard(8, 2, (1, 0, 0), (0, 0, 1))
    assert tuple(board[-1, 0]) == (255, 0, 0) and tuple(board[0, 0]) == (0, 0, 255)


@pytest.mark.parametrize("build,match", [
    (lambda: Texture(np.zeros((4, 4, 2), np.uint8)), "shape"),
    (lambda: Texture(np.zeros((4, 4, 3), np.int32)), "uint8 or float32"),
    (lambda: Texture(np.zeros((4, 4, 3), np.uint8), filter="bicubic"), "filter"),
    (lambda: Texture(np.zeros((4, 4, 3), np.uint8), wrap="border"), "wrap"),
    (lambda: Texture(np.zeros((4, 4, 3), np.uint8), levels=[np.zeros((3, 3, 3), np.uint8)]), "must be 2x2"),
    (lambda: Texture("/nonexistent/x.png"), "not found"),
])
def test_bad_textures_are_refused(build, match):
    with pytest.raises(TextureError, match=match):
        build()


def test_unreadable_and_truncated_images(tmp_path):
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png at all")
    with pytest.raises(TextureError, match="cannot read"):
        Texture(bad)
    good = tmp_path / "good.png"
    Image.fromarray(np.random.default_rng(0).integers(0, 256, (64, 64, 3), dtype=np.uint8)).save(good)
    truncated = tmp_path / "truncated.png"
    truncated.write_bytes(good.read_bytes()[:200])
    with pytest.raises(TextureError, match="cannot read"):
        Texture(truncated)
    assert Texture(good).srgb is False  # no sRGB chunk in the file
    from PIL import ImageCms

    icc = ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes()
    Image.fromarray(checkerboard(8, 2)).save(tmp_path / "srgb.png", icc_profile=icc)  # the file says sRGB
    assert Texture(tmp_path / "srgb.png").srgb is True
    assert Texture(tmp_path / "srgb.png", srgb=False).srgb is False


def test_scene_file_texture_commands(gl_available, tmp_path):
    from renderer.render.offscreen import OffscreenRenderer
    from renderer.loaders.scene_file import load_scene

    Image.fromarray(np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]], np.uint8)).save(tmp_path / "t.png")
    (tmp_path / "s.txt").write_text(
        "size 64 64\ncamera 0 0 3 0 0 0 0 1 0 36.87\nambient 1 1 1\n"
        "texture t.png nearest\n"
        "vertextex -1 -1 0 0 0\nvertextex 1 -1 0 1 0\nvertextex 1 1 0 1 1\nvertextex -1 1 0 0 1\n"
        "tritex 0 1 2\ntritex 0 2 3\n"
        "texture none\nvertex 0 0 5\nvertex 0.1 0 5\nvertex 0 0.1 5\ntri 0 1 2\n")
    scene = load_scene(tmp_path / "s.txt")
    d = scene.collect()[0]
    assert d[0].material.texture is not None and d[0].material.texture.filter == "nearest"
    assert d[0].mesh.texcoords is not None and d[1].material.texture is None
    with OffscreenRenderer(64, 64, samples=1) as r:
        out = r.render(scene)
    # fovy 36.87 at distance 3 shows y in [-1, 1]: the quad fills the view
    assert tuple(out[48, 16, :3]) == (0, 0, 255)  # bottom-left texel
    assert tuple(out[16, 48, :3]) == (0, 255, 0)  # top-right texel (image row 0, column 1)


def test_scene_file_texscale_vertexnormaltex_and_missing_image(tmp_path):
    from renderer.loaders.scene_file import parse_scene

    scene = parse_scene("camera 0 0 3 0 0 0 0 1 0 40\ntexscale 4 2\n"
                        "vertexnormaltex 0 0 0 0 0 1 0 0\nvertexnormaltex 1 0 0 0 0 1 1 0\nvertexnormaltex 0 1 0 0 0 1 0 1\n"
                        "trinormaltex 0 1 2\n")
    d = scene.collect()[0][0]
    assert d.material.uv_scale == (4, 2) and d.mesh.texcoords.tolist()[1] == [1, 0]
    with pytest.raises(SceneError) as info:
        parse_scene("camera 0 0 3 0 0 0 0 1 0 40\n\ntexture missing.png\n", path=str(tmp_path / "m.txt"))
    msg = str(info.value)
    assert "m.txt:3:" in msg and "missing.png" in msg and "not found" in msg
    with pytest.raises(SceneError, match="tritex: index 3 is out of range"):
        parse_scene("camera 0 0 3 0 0 0 0 1 0 40\nvertextex 0 0 0 0 0\ntritex 0 0 3\n")


def test_imported_meshes_keep_their_texture_coordinates_and_base_colour_image(gl_available, tmp_path):
    from renderer.render.offscreen import OffscreenRenderer
    from renderer.loaders.scene_file import load_scene

    Image.fromarray(checkerboard(64, 4, (1, 0, 0), (0, 0, 1))).save(tmp_path / "tex.png")
    (tmp_path / "quad.mtl").write_text("newmtl m\nKd 1 1 1\nmap_Kd tex.png\n")
    (tmp_path / "quad.obj").write_text(
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
        "usemtl m\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
    (tmp_path / "s.txt").write_text("size 64 64\ncamera 0 0 3 0 0 0 0 1 0 36.87\nambient 1 1 1\nmesh quad.obj\n")
    scene = load_scene(tmp_path / "s.txt")
    with OffscreenRenderer(64, 64, samples=1) as r:
        out = r.render(scene)
    # 4x4 checks of 16 pixels, red at the bottom-left as the OBJ's vt (0, 0) says
    assert tuple(out[60, 3, :3]) == (255, 0, 0)
    assert tuple(out[60, 20, :3]) == (0, 0, 255)
    assert tuple(out[3, 3, :3]) == (0, 0, 255)


def test_decompression_bombs_are_refused(tmp_path, monkeypatch):
    import PIL.Image

    path = tmp_path / "bomb.png"
    Image.fromarray(np.zeros((64, 64, 3), np.uint8)).save(path)
    monkeypatch.setattr(PIL.Image, "MAX_IMAGE_PIXELS", 1000)  # Pillow refuses beyond twice its limit
    with pytest.raises(TextureError, match="too large to decode safely"):
        Texture(path)
