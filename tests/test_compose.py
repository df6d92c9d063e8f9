"""Features compose: every material field, mesh mode, scene field and render option
against every method and every output (issue 22).

Each cell either draws what an independent expectation says or raises the named
error; nothing is dropped silently:

* **methods**: ``raytrace`` draws the case as the rasterizer's reference does
  (coverage and colour of a convex object under one light, where the two methods
  agree by construction), or refuses with an ``ArgumentError`` that names the
  case's feature and its node; ``auto`` then rasterizes (the same image as
  ``raster``), and a file with an HW3-only command is ray-traced by ``auto`` only
  when nothing in it is refused;
* **outputs**: with a transparent background the colour's alpha is the colour
  pass's coverage (single-sampled: the pixel centres); depth, distance, normals,
  instance ids and segmentation must cover exactly those pixels, and the depth of
  a plane facing the camera is its distance;
* **values**: a few cells are checked against the lighting equation by hand (the
  headlight, sRGB through a pass over the image).

Images are tiny (32x32) so that the whole matrix runs in seconds.
"""

from __future__ import annotations

import numpy as np
import pytest

from pathlib import Path

from renderer import (Camera, DirectionalLight, Material, Mesh, PbrMaterial, PointLight, Program, Scene, Texture,
                      shapes)
from renderer.errors import ArgumentError
from renderer.render.post import FXAA, ToneMap

SIZE = 32
EYE = (0.0, 0.0, 3.0)
CAMERA = Camera.perspective(50, near=0.5, far=10.0).look_at(EYE, (0, 0, 0), (0, 1, 0))
CLEAR = (0.0, 0.0, 0.0, 0.0)  # transparent: alpha is coverage


def _half_alpha_texture() -> Texture:
    """White, alpha 1 on the left half (u < 0.5) and 0 on the right."""
    image = np.full((8, 8, 4), 255, np.uint8)
    image[:, 4:, 3] = 0
    return Texture(image, filter="nearest")


def _patch_mesh() -> Mesh:
    """One flat bicubic Bezier patch over [-1, 1]^2 at z = 0, facing +z."""
    t = np.linspace(-1.0, 1.0, 4)
    points = np.array([(x, y, 0.0) for y in t for x in t])
    return Mesh(points, mode="patches", tessellation=8)


def _quad(colors=None) -> Mesh:
    return Mesh([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], indices=[0, 1, 2, 0, 2, 3],
                texcoords=[(0, 0), (1, 0), (1, 1), (0, 1)], colors=colors)


PLAIN = dict(diffuse=(0.7, 0.5, 0.3), ambient=(0.1, 0.1, 0.1))
USER = Path(__file__).parent / "fixtures" / "user_shaders"
TOON = Path(__file__).parent.parent / "shaders" / "examples" / "toon.frag"


def _swollen() -> Material:
    """A user's vertex stage that moves every vertex 0.3 out along its normal."""
    return Material(**PLAIN, shader=Program.from_files(vertex=USER / "swell.vert", uniforms={"swell": 0.3}))

#: name -> (mesh factory, material factory, the feature name the ray tracer must give if it refuses)
CASES = {
    "sphere": (lambda: shapes.sphere(1.0, 24, 12), lambda: Material(**PLAIN), None),
    "quad": (_quad, lambda: Material(**PLAIN), None),
    "specular": (lambda: shapes.sphere(1.0, 24, 12),
                 lambda: Material(**PLAIN, specular=(0.5, 0.5, 0.5), shininess=20), None),
    "torrance-sparrow": (lambda: shapes.sphere(1.0, 24, 12),
                         lambda: Material(**PLAIN, specular=(0.5, 0.5, 0.5), illumination="torrance-sparrow",
                                          roughness=0.4), None),
    "emission": (_quad, lambda: Material(emission=(0.2, 0.6, 0.4), ambient=(0, 0, 0)), None),
    "vertex colours": (lambda: _quad([(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0)]),
                       lambda: Material(diffuse=(1, 1, 1), ambient=(0.1, 0.1, 0.1)), None),
    "texture": (_quad, lambda: Material(**PLAIN, texture=_half_alpha_texture()), "texture"),
    "unlit": (_quad, lambda: Material(diffuse=(0.3, 0.6, 0.9), unlit=True), "unlit"),
    "flat shading": (lambda: shapes.sphere(1.0, 24, 12), lambda: Material(**PLAIN, shading="flat"), "shading"),
    "gouraud shading": (lambda: shapes.sphere(1.0, 24, 12), lambda: Material(**PLAIN, shading="gouraud"),
                        "shading"),
    "material edges": (_quad, lambda: Material(**PLAIN, edges=(1, 1, 0)), "edges"),
    "face normals": (lambda: shapes.sphere(1.0, 12, 6), lambda: Material(**PLAIN, face_normals=True),
                     "face_normals"),
    "user fragment shader": (lambda: shapes.sphere(1.0, 24, 12),
                             lambda: Material(**PLAIN, shader=Program.from_files(fragment=TOON)), "shader"),
    "user vertex shader": (lambda: shapes.sphere(0.6, 24, 12), _swollen, "shader"),
    "material wireframe": (_quad, lambda: Material(**PLAIN, wireframe=True), "wireframe"),
    "culled open quad": (_quad, lambda: Material(**PLAIN, double_sided=False), "double_sided"),
    "points": (lambda: Mesh(np.array([(x, y, 0.0) for x in (-0.5, 0, 0.5) for y in (-0.5, 0, 0.5)]),
                            mode="points"),
               lambda: Material(diffuse=(1, 0, 0), unlit=True, point_size=3.0), "point"),
    "lines": (lambda: Mesh([(-1, -1, 0), (1, 1, 0), (-1, 1, 0), (1, -1, 0)], mode="lines"),
              lambda: Material(diffuse=(0, 1, 0), unlit=True, line_width=2.0), "line"),
    "patch": (_patch_mesh, lambda: Material(**PLAIN), "patch"),
    "pbr patch": (_patch_mesh, lambda: PbrMaterial(base_color=(0.8, 0.4, 0.2), metallic=0.0, roughness=0.6,
                                                   ambient=(0.1, 0.1, 0.1)), "patch"),
    "pbr": (lambda: shapes.sphere(1.0, 24, 12),
            lambda: PbrMaterial(base_color=(0.8, 0.4, 0.2), metallic=0.0, roughness=0.6, ambient=(0.1, 0.1, 0.1)),
            "PbrMaterial"),
    "pbr metal": (lambda: shapes.sphere(1.0, 24, 12),
                  lambda: PbrMaterial(base_color=(0.9, 0.8, 0.5), metallic=1.0, roughness=0.3), "PbrMaterial"),
    "pbr vertex colours": (lambda: _quad([(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0)]),
                           lambda: PbrMaterial(base_color=(0.5, 0.5, 0.5), metallic=0.0, roughness=1.0),
                           "PbrMaterial"),
    "pbr base map": (_quad, lambda: PbrMaterial(base_color_texture=_half_alpha_texture(), metallic=0.0), None),
    "alpha mask": (_quad, lambda: PbrMaterial(base_color_texture=_half_alpha_texture(), metallic=0.0,
                                              alpha_mode="mask"), None),
    "alpha blend": (_quad, lambda: PbrMaterial(base_color=(0.2, 0.9, 0.2, 0.5), metallic=0.0, alpha_mode="blend"),
                    "alpha_mode"),
    "vertex alpha mask": (lambda: _quad([(1, 1, 1, 1), (1, 1, 1, 0), (1, 1, 1, 0), (1, 1, 1, 1)]),
                          lambda: PbrMaterial(metallic=0.0, alpha_mode="mask"), "alpha_mode"),
}

#: render() options the ray tracer never draws, and the word its refusal must hold
RASTER_OPTIONS = {
    "edges": (dict(edges=True), "edges"),
    "wireframe": (dict(wireframe=True), "wireframe"),
    "normal_lines": (dict(normal_lines="vertex"), "normal_lines"),
    "post": (dict(post=[ToneMap(curve="clamp")]), "post"),
    "shading": (dict(shading="flat"), "shading"),
    "no shadows": (dict(shadows=False), "shadows"),
    "outputs": (dict(outputs="color,depth"), "outputs"),
}


def scene_of(case: str, dialect_commands=("hw3",), background=CLEAR) -> Scene:
    mesh_of, material_of, _ = CASES[case]
    scene = Scene(background=background, dialect="hw3", dialect_commands=dialect_commands)
    scene.add(mesh_of(), material=material_of(), name=case.replace(" ", "-"), id=7)
    scene.add(PointLight(position=(1.0, 1.5, 4.0), color=(1, 1, 1)))
    return scene


def interior(mask: np.ndarray) -> np.ndarray:
    """Pixels whose 4 neighbours are in ``mask`` too (silhouettes differ by a pixel
    between methods)."""
    inner = mask.copy()
    inner[1:] &= mask[:-1]
    inner[:-1] &= mask[1:]
    inner[:, 1:] &= mask[:, :-1]
    inner[:, :-1] &= mask[:, 1:]
    return inner


@pytest.fixture(scope="module")
def renderer_(gl_available):
    from renderer.render.offscreen import OffscreenRenderer

    r = OffscreenRenderer(SIZE, SIZE, samples=1)
    yield r
    r.close()


# ---------------------------------------------------------------------------------- methods
@pytest.mark.parametrize("case", sorted(CASES))
def test_every_case_is_traced_as_rasterized_or_refused_by_name(renderer_, case):
    r = renderer_
    scene = scene_of(case)
    raster = r.render(scene, CAMERA, method="raster", shadows=False)
    assert r.last_method == "raster"
    assert (raster[:, :, 3] > 0).sum() > 20, "the rasterizer draws every case"
    feature = CASES[case][2]
    try:
        traced = r.render(scene, CAMERA, method="raytrace")
    except ArgumentError as exc:
        message = str(exc)
        assert feature is not None, f"{case}: the ray tracer refused what it must draw: {message}"
        assert feature in message and repr(case.replace(" ", "-")) in message, message
        auto = r.render(scene, CAMERA, method="auto", shadows=False)
        assert r.last_method == "raster"
        assert np.array_equal(auto, raster), "auto rasterizes what the ray tracer refuses"
        return
    assert r.last_method == "raytrace"
    covered_r, covered_t = raster[:, :, 3] > 0, traced[:, :, 3] > 0
    assert (covered_r != covered_t).sum() <= max(4, 0.05 * covered_r.sum()), "the same pixels are covered"
    inner = interior(covered_r & covered_t)
    difference = np.abs(raster[inner, :3].astype(int) - traced[inner, :3].astype(int))
    assert np.percentile(difference, 95) <= 3, f"{case}: traced colours differ from rasterized ones"
    assert r.render(scene, CAMERA, method="auto") is not None and r.last_method == "raytrace"


@pytest.mark.parametrize("option", sorted(RASTER_OPTIONS))
def test_raster_options_are_refused_by_the_ray_tracer_by_name_and_rasterized_by_auto(renderer_, option):
    r = renderer_
    scene = scene_of("sphere")
    kwargs, word = RASTER_OPTIONS[option]
    with pytest.raises(ArgumentError, match=word):
        r.render(scene, CAMERA, method="raytrace", **kwargs)
    r.render(scene, CAMERA, method="auto", **kwargs)
    assert r.last_method == "raster"


def test_a_neutral_file_is_rasterized_and_an_hw3_file_traced(renderer_):
    from renderer.loaders.scene_file import parse_scene

    neutral = parse_scene("camera 0 0 3 0 0 0 0 1 0 50\nambient 0.1 0.1 0.1\ndiffuse 1 0 0\n"
                          "translate 0 0 0\nscale 1 1 1\n")
    hw3 = parse_scene("camera 0 0 3 0 0 0 0 1 0 50\nsphere 0 0 0 1\n")
    assert neutral.dialect_commands == frozenset() and hw3.dialect_commands == {"hw3"}
    renderer_.render(hw3, method="auto")
    assert renderer_.last_method == "raytrace"
    renderer_.render(neutral, method="auto")
    assert renderer_.last_method == "raster"


def test_an_environment_is_traced_or_refused_by_name(renderer_):
    from renderer import Environment

    scene = scene_of("sphere")
    scene.environment = Environment(np.full((4, 8, 3), 0.5, np.float32))
    try:
        traced = renderer_.render(scene, CAMERA, method="raytrace")
    except ArgumentError as exc:
        assert "environment (the scene)" in str(exc)
        renderer_.render(scene, CAMERA, method="auto")
        assert renderer_.last_method == "raster"
        return
    # drawn: rays that miss see the environment, not the background
    assert (traced[0, 0, :3] > 0).all()


# ---------------------------------------------------------------------------------- outputs
GEOMETRY = ("depth", "distance", "normals", "instance", "segmentation")


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_output_covers_the_pixels_the_colour_covers(renderer_, case):
    scene = scene_of(case)
    classes = {case.replace(" ", "-"): 3}
    result = renderer_.render(scene, CAMERA, outputs=("color",) + GEOMETRY, classes=classes, method="auto")
    covered = result.color[:, :, 3] > 0
    assert covered.sum() > 20
    assert np.array_equal(np.isfinite(result.depth), covered), "depth"
    assert np.array_equal(np.isfinite(result.distance), covered), "distance"
    assert np.array_equal(np.any(result.normals != 0, axis=2), covered), "normals"
    assert np.array_equal(result.instance >= 0, covered) and set(np.unique(result.instance[covered])) == {7}
    assert np.array_equal(result.segmentation == 3, covered), "segmentation"


def test_a_cut_out_is_a_hole_in_depth_ids_and_shadows(renderer_):
    """An alpha-MASK quad (its right half transparent) in front of a wall: where it
    is cut out, the depth is the wall's and the id the wall's, and a light behind
    the camera casts the quad's shadow onto the wall through its left half only."""
    scene = Scene(background=(0, 0, 0))
    scene.add(_quad(), material=PbrMaterial(base_color_texture=_half_alpha_texture(), metallic=0.0,
                                            alpha_mode="mask", double_sided=True),
              matrix=np.diag([0.5, 0.5, 1.0, 1.0]), id=1, name="leaf")
    wall = np.eye(4)
    wall[2, 3] = -1.0
    scene.add(shapes.plane(6.0), material=Material(diffuse=(1, 1, 1), ambient=(0, 0, 0)), matrix=wall, id=2)
    scene.add(DirectionalLight(direction=(0, 0, 1), color=(1, 1, 1)))
    r = renderer_
    result = r.render(scene, CAMERA, outputs="color,depth,instance", shadows=True)
    # the quad spans x in [-0.5, 0.5] at z = 0: its projection, by the camera's matrices
    centre_row = SIZE // 2
    from renderer import transforms

    def column(x, z):
        w = transforms.project(np.array([[x, 0.0, z]]), np.eye(4), CAMERA.view, CAMERA.projection_matrix(1.0),
                               (0, 0, SIZE, SIZE)).window[0]
        return int(w[0])

    left, right = column(-0.25, 0.0), column(0.25, 0.0)
    assert result.instance[centre_row, left] == 1 and result.instance[centre_row, right] == 2
    assert result.depth[centre_row, left] == pytest.approx(3.0, abs=1e-3)
    assert result.depth[centre_row, right] == pytest.approx(4.0, abs=1e-3)
    # the wall seen through the cut-out is lit: the quad's transparent half casts no shadow
    through = column(0.25, -1.0)
    assert result.instance[centre_row, through] == 2
    assert result.color[centre_row, through, 0] > 200, "the cut-out half casts no shadow"
    # and where the quad is opaque, its shadow falls: the wall behind its left half, seen past its edge
    below = r.render(scene, Camera.perspective(50, near=0.5, far=10.0).look_at((0, -2.5, 3), (0, 0, -1), (0, 1, 0)),
                     outputs="color,instance", shadows=True)
    wall = below.instance == 2
    assert (below.color[wall, 0] < 30).sum() > 10, "the opaque half shadows the wall"


# ---------------------------------------------------------------------------------- values
def _srgb(c: float) -> float:
    return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def test_a_headlight_lights_torrance_sparrow_and_pbr_surfaces(renderer_):
    """A point light at the eye, head-on on a quad: V = L = H, so 1 - V.H is 0 (or
    rounds just below it); lit by the equation, never NaN-black."""
    for material, expected in (
            (Material(diffuse=(0.5, 0.5, 0.5), ambient=(0.1, 0.1, 0.1), illumination="torrance-sparrow",
                      specular=(0, 0, 0), roughness=0.5), 0.6),
            (PbrMaterial(base_color=(0.5, 0.5, 0.5), metallic=0.0, roughness=1.0, ambient=(0.1, 0.1, 0.1)), None)):
        scene = Scene(background=(0, 0, 0))
        scene.add(_quad(), material=material)
        scene.add(PointLight(position=EYE, color=(1, 1, 1)))
        image = renderer_.render(scene, CAMERA)
        centre = image[SIZE // 2, SIZE // 2, :3].astype(int)
        if expected is None:  # pbr: (1 - F) base / pi * pi + ambient * base, F = 0.04 at normal incidence
            # plus the GGX lobe head-on: D(alpha=1) = 1/pi, V = 1/(4) * ... (at N.L = N.V = 1: 1/4)
            d_ggx, vis = 1 / np.pi, 0.25
            f = 0.04
            expected = (1 - f) * 0.5 + np.pi * f * d_ggx * vis + 0.05
        assert np.all(np.abs(centre - expected * 255) <= 2), (type(material).__name__, centre, expected * 255)


@pytest.mark.parametrize("kind", ["course", "pbr"])
def test_srgb_is_encoded_once_through_a_pass_over_the_image(gl_available, kind):
    """A surface of linear colour 0.2 (unlit emission) under srgb=True: 124 with or
    without a pass over the image that leaves a flat region as it is."""
    from renderer.render.offscreen import OffscreenRenderer

    material = (Material(emission=(0.2, 0.2, 0.2), ambient=(0, 0, 0)) if kind == "course"
                else PbrMaterial(emissive=(0.2, 0.2, 0.2), base_color=(0, 0, 0), metallic=0.0))
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.plane(8.0), material=material)
    expected = round(_srgb(0.2) * 255)
    assert expected == 124
    with OffscreenRenderer(SIZE, SIZE, samples=1, srgb=True) as r:
        for post in (None, [FXAA()], [ToneMap(curve="clamp")]):
            image = r.render(scene, CAMERA, post=post)
            assert abs(int(image[SIZE // 2, SIZE // 2, 0]) - expected) <= 1, (post, image[SIZE // 2, SIZE // 2])


def test_edges_are_drawn_on_pbr_surfaces_too(renderer_):
    for material in (Material(diffuse=(1, 1, 1), ambient=(1, 1, 1)),
                     PbrMaterial(base_color=(1, 1, 1), emissive=(1, 1, 1), metallic=0.0)):
        scene = Scene(background=(0, 0, 0))
        scene.add(_quad(), material=material)
        plain = renderer_.render(scene, CAMERA)
        edged = renderer_.render(scene, CAMERA, edges=True)
        # the quad's diagonal from (-1, -1) to (1, 1) is an edge, through the pixel centres of window
        # row = column (image row SIZE - 1 - column): black over white there
        diagonal = [(SIZE - 1 - i, i) for i in range(SIZE // 2 - 3, SIZE // 2 + 3)]
        assert all(plain[y, x, 0] == 255 for y, x in diagonal), type(material).__name__
        assert all(edged[y, x, 0] < 64 for y, x in diagonal), type(material).__name__
        assert edged[SIZE // 2 - 4, SIZE // 2 - 4, 0] == 255, "away from the edges the surface is as it was"


def test_a_render_texture_in_a_pbr_slot_is_drawn(renderer_):
    from renderer import RenderTexture

    source = Scene(background=(1, 0, 0))  # a red picture
    monitor = RenderTexture(Camera.perspective(40).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0)), 16, 16, scene=source)
    scene = Scene(background=(0, 0, 0))
    scene.add(_quad(), material=PbrMaterial(base_color=(0, 0, 0), emissive=(1, 1, 1), emissive_texture=monitor,
                                            metallic=0.0))
    scene.add(_quad(), material=Material(diffuse=(0, 0, 1), ambient=(0, 0, 0)), matrix=np.diag([0.1, 0.1, 1, 1]))
    image = renderer_.render(scene, CAMERA)
    assert tuple(image[4 + SIZE // 4, SIZE // 2, :3]) == (255, 0, 0)


def test_a_fitted_depth_range_holds_the_object_transform(renderer_):
    """HW3 cameras fit near/far to the scene; an object_transform (the HW2 viewer's
    translate) that moves the object 5 units back must be fitted as drawn: the
    rasterizer shows the object where the ray tracer does."""
    scene = scene_of("sphere")
    fitted = Camera.perspective(50).look_at(EYE, (0, 0, 0), (0, 1, 0))  # near, far None: fitted
    back = np.eye(4)
    back[2, 3] = -5.0
    raster = renderer_.render(scene, fitted, back, method="raster", shadows=False)
    traced = renderer_.render(scene, fitted, back, method="raytrace")
    covered = raster[:, :, 3] > 0
    assert covered.sum() > 20
    assert (covered != (traced[:, :, 3] > 0)).sum() <= 10  # the corners of a tessellated sphere's outline


#: render() options of the rasterizer, each with every output: (keywords, changes coverage?)
RASTER_WITH_OUTPUTS = {
    "wireframe": dict(wireframe=True),
    "edges": dict(edges=True),
    "shading flat": dict(shading="flat"),
    "illumination": dict(illumination="torrance-sparrow"),
    "shadows": dict(shadows=True),
    "tone map": dict(post=[ToneMap(curve="clamp")]),
    "object_transform": dict(object_transform=np.diag([0.5, 1.0, 1.0, 1.0])),
}


@pytest.mark.parametrize("option", sorted(RASTER_WITH_OUTPUTS))
@pytest.mark.parametrize("case", ["sphere", "alpha mask", "points", "patch", "pbr patch", "user vertex shader", "pbr"])
def test_render_options_reach_every_output(renderer_, option, case):
    """Each option with every output: the geometry outputs cover what the colour
    covers (a wireframe's lines, a squeezed object, a cut-out), and options that
    only colour (edges, illumination, shadows, a tone map) leave them as they are."""
    scene = scene_of(case)
    kwargs = dict(RASTER_WITH_OUTPUTS[option])
    transform = kwargs.pop("object_transform", None)
    result = renderer_.render(scene, CAMERA, transform, outputs=("color",) + GEOMETRY, classes={}, **kwargs)
    assert result.method == "raster"
    covered = result.color[:, :, 3] > 0
    assert covered.sum() > 5
    assert np.array_equal(np.isfinite(result.depth), covered)
    assert np.array_equal(result.instance >= 0, covered)
    assert np.array_equal(np.any(result.normals != 0, axis=2), covered)
    if option in ("edges", "illumination", "shadows", "tone map"):
        plain = renderer_.render(scene, CAMERA, outputs=GEOMETRY, classes={})
        assert np.array_equal(plain.depth, result.depth) and np.array_equal(plain.instance, result.instance)


def test_normal_lines_with_geometry_outputs_are_refused_by_name(renderer_):
    """Normal lines are drawn over the colour only: with depth or ids they would cover
    pixels no other output covers, so the call says so instead."""
    scene = scene_of("sphere")
    with pytest.raises(ArgumentError, match="normal_lines"):
        renderer_.render(scene, CAMERA, outputs="color,depth", normal_lines="vertex")
    assert renderer_.render(scene, CAMERA, outputs="color", normal_lines="vertex").color is not None


def test_an_environment_changes_the_colour_only(renderer_):
    from renderer import Environment

    scene = scene_of("pbr", background=(0, 0, 0))
    plain = renderer_.render(scene, CAMERA, outputs=("color",) + GEOMETRY, classes={})
    scene.environment = Environment(np.full((4, 8, 3), 0.5, np.float32))
    lit = renderer_.render(scene, CAMERA, outputs=("color",) + GEOMETRY, classes={})
    assert (lit.color[0, 0, :3] > 0).all() and (plain.color[0, 0, :3] == 0).all()  # the background is it
    for name in GEOMETRY:
        assert np.array_equal(getattr(plain, name), getattr(lit, name), equal_nan=True), name


def test_a_pbr_patch_is_lit_as_the_same_surface_made_of_triangles(renderer_):
    """A flat Bezier patch and the quad it spans, under one PbrMaterial and one light:
    the same colours (patch meshes were drawn as nothing with a PbrMaterial)."""
    material = PbrMaterial(base_color=(0.8, 0.4, 0.2), metallic=0.3, roughness=0.5, ambient=(0.1, 0.1, 0.1))
    images = []
    for mesh in (_patch_mesh(), _quad()):
        scene = Scene(background=CLEAR)
        scene.add(mesh, material=material)
        scene.add(PointLight(position=(1.0, 1.5, 4.0), color=(1, 1, 1)))
        images.append(renderer_.render(scene, CAMERA))
    patch, quad = images
    covered = interior((patch[:, :, 3] > 0) & (quad[:, :, 3] > 0))
    assert covered.sum() > 100 and np.array_equal(patch[:, :, 3] > 0, quad[:, :, 3] > 0)
    assert np.abs(patch[covered, :3].astype(int) - quad[covered, :3].astype(int)).max() <= 2


# ---------------------------------------------------------------------------------- the command line
def _png(path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB")).astype(int)


def test_renderer_render_draws_a_blended_gltf_over_the_scene_behind_it(gl_available, tmp_path):
    """A scene file (HW3 commands: `point`, `vertex`, `tri`) with a red wall and, in
    front of its left half, a glTF quad of alpha 0.4 BLEND green: by default (auto)
    the glass is drawn over the wall, whichever method draws it: six tenths of the
    wall's red shows through it (the glass has no red but its few per cent of
    Fresnel reflection) and green is added. The light is off to the right, so the
    glass's shadow falls to the left of what is seen through it."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from gltf_files import Gltf, quad
    from renderer.cli import main

    g = Gltf()
    positions, normals, uvs, indices = quad(0.5)
    glass = g.material(base_color=[0.0, 1.0, 0.0, 0.4], metallic=0.0, roughness=1.0, alphaMode="BLEND")
    g.node(mesh=g.mesh([g.primitive(positions, normals, uvs, indices, material=glass)]), translation=(-0.5, 0, 0.5))
    g.save(tmp_path / "glass.gltf")
    wall = ("size 64 48\ncamera 0 0 3 0 0 0 0 1 0 45\npoint 3 0 3 1 1 1\nambient 0 0 0\n"
            "diffuse 1 0 0\nvertex -2 -2 0\nvertex 2 -2 0\nvertex 2 2 0\nvertex -2 2 0\ntri 0 1 2\ntri 0 2 3\n")
    (tmp_path / "scene.txt").write_text(wall + "mesh glass.gltf\n")
    (tmp_path / "bare.txt").write_text(wall)
    assert main(["render", str(tmp_path / "scene.txt"), "-o", str(tmp_path / "out.png")]) == 0
    assert main(["render", str(tmp_path / "bare.txt"), "-o", str(tmp_path / "bare.png")]) == 0
    image, bare = _png(tmp_path / "out.png"), _png(tmp_path / "bare.png")
    at = (24, 26)  # the wall at x = -0.3, seen through the glass at x = -0.25; lit (its shadow is left of x = -0.6)
    assert bare[at][0] > 100 and bare[at][1] < 5
    seen = image[at]
    assert abs(seen[0] - 0.6 * bare[at][0]) <= 10 and seen[1] > 20, (seen, bare[at])
    # beside the glass the wall is as it was (within the methods' rounding: the bare wall is ray-traced)
    assert np.abs(image[24, 50] - bare[24, 50]).max() <= 2


def test_renderer_render_draws_a_patch_file_as_the_patch(gl_available, tmp_path):
    """`vertex` lines (HW3), `tessellation 16` and a flat `patch` over [-1, 1]^2: by
    default the patch is drawn (it was an empty image: the ray tracer dropped it)."""
    from renderer.cli import main

    grid = "".join(f"vertex {x} {y} 0\n" for y in (-1, -1 / 3, 1 / 3, 1) for x in (-1, -1 / 3, 1 / 3, 1))
    (tmp_path / "patch.txt").write_text(
        "size 64 64\ncamera 0 0 3 0 0 0 0 1 0 60\npoint 0 0 3 1 1 1\nambient 0 0 0\ndiffuse 0 0 1\n"
        + grid + "tessellation 16\npatch " + " ".join(str(k) for k in range(16)) + "\n")
    assert main(["render", str(tmp_path / "patch.txt"), "-o", str(tmp_path / "patch.png")]) == 0
    image = _png(tmp_path / "patch.png")
    covered = image[:, :, 2] > 100
    # the patch spans x, y in [-1, 1] at distance 3 under a 60-degree field of view
    half = 32 * 1 / (3 * np.tan(np.radians(30)))
    assert abs(covered.sum() - (2 * half) ** 2) <= 4 * 2 * half + 8, covered.sum()
    assert covered[32, 32] and not covered[2, 2]


@pytest.mark.parametrize("alpha, shadowed", [(0.4, False), (0.8, True)])
def test_a_blended_surface_casts_a_shadow_map_where_its_alpha_is_at_least_a_half(renderer_, alpha, shadowed):
    scene = Scene(background=(0, 0, 0))
    scene.add(_quad(), material=PbrMaterial(base_color=(0, 1, 0, alpha), metallic=0.0, alpha_mode="blend"),
              matrix=np.diag([0.5, 0.5, 1.0, 1.0]))
    wall = np.eye(4)
    wall[2, 3] = -1.0
    scene.add(shapes.plane(6.0), material=Material(diffuse=(1, 0, 0), ambient=(0, 0, 0)), matrix=wall)
    scene.add(DirectionalLight(direction=(0, 0, 1), color=(1, 1, 1)))
    below = Camera.perspective(50, near=0.5, far=10.0).look_at((0, -2.5, 3), (0, 0, -1), (0, 1, 0))
    lit = renderer_.render(scene, below, shadows=False)
    mapped = renderer_.render(scene, below, shadows=True)
    darker = (mapped[:, :, 0].astype(int) < lit[:, :, 0].astype(int) - 60).sum()
    assert (darker > 10) == shadowed, darker


# ---------------------------------------------------------------------------------- the path tracer (issue 23)
def path_scene(case: str, specular: bool = True) -> Scene:
    """The case as the path tracer's reference: ambient 0 (the path tracer computes
    indirect light instead, and a lone convex object or quad under one light has
    none), so that the rasterizer draws exactly the direct light; ``specular=False``
    leaves a course material's specular out."""
    mesh_of, material_of, _ = CASES[case]
    material = material_of()
    material.ambient = (0.0, 0.0, 0.0)
    if not specular and hasattr(material, "specular"):
        material.specular = (0.0, 0.0, 0.0)
    scene = Scene(background=CLEAR, dialect="hw3", dialect_commands=("hw3",))
    scene.add(mesh_of(), material=material, name=case.replace(" ", "-"), id=7)
    scene.add(PointLight(position=(1.0, 1.5, 4.0), color=(1, 1, 1)))
    return scene


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_case_is_path_traced_as_its_direct_light_or_refused_by_name(renderer_, case):
    """``pathtrace`` draws the case as the rasterizer draws its direct light (one
    light, no environment; the course's Blinn-Phong lobe is energy-normalised in the
    path tracer, so for ``specular`` only the pixels its highlight leaves alone are
    compared), with every output: the geometry outputs are the rasterizer's, exactly;
    or it refuses with an ArgumentError naming the feature and the node."""
    r = renderer_
    names = ("color",) + GEOMETRY + ("radiance", "albedo")
    classes = {case.replace(" ", "-"): 3}
    try:
        traced = r.render(path_scene(case), CAMERA, method="pathtrace", spp=32, outputs=names, classes=classes)
    except ArgumentError as exc:
        message = str(exc)
        feature = CASES[case][2]
        assert feature is not None, f"{case}: the path tracer refused what it must draw: {message}"
        assert "pathtrace" in message and feature in message and repr(case.replace(" ", "-")) in message, message
        return
    assert r.last_method == "pathtrace" and traced.method == "pathtrace"
    raster = r.render(path_scene(case), CAMERA, method="raster", shadows=False, outputs=("color",) + GEOMETRY,
                      classes=classes)
    for name in GEOMETRY:
        assert np.array_equal(traced[name], raster[name], equal_nan=True), name
    # the rasterizer covers pixel centres, the path tracer's samples the whole pixel: every pixel
    # whose centre is covered has samples that hit, and those that hit only off-centre are next to one
    covered_r, covered_t = raster.color[:, :, 3] > 0, traced.color[:, :, 3] > 0
    assert (covered_r & ~covered_t).sum() <= 4, "the same pixels are covered"
    assert (covered_t & interior(~covered_r)).sum() <= 4, "the same pixels are covered"
    inner = interior(covered_r & covered_t)
    if case == "specular":
        diffuse_only = r.render(path_scene(case, specular=False), CAMERA, method="raster", shadows=False)
        inner &= np.all(diffuse_only[:, :, :3] == raster.color[:, :, :3], axis=2)
    assert inner.sum() > 20
    difference = np.abs(raster.color[inner, :3].astype(int) - traced.color[inner, :3].astype(int))
    # 4 levels: rounding, and the mean over a pixel against its centre; the metal's saturated
    # highlight is clamped per sample by the rasterizer and after the mean by the path tracer, on
    # 24 x 12 facets against the exact sphere (measured 5 levels; 2 elsewhere)
    tolerance = 6 if case == "pbr metal" else 4
    assert np.percentile(difference, 95) <= tolerance, f"{case}: path-traced colours differ from the direct light"


@pytest.mark.parametrize("option", sorted(RASTER_OPTIONS))
def test_raster_options_are_refused_by_the_path_tracer_by_name_but_outputs(renderer_, option):
    scene = scene_of("sphere")
    kwargs, word = RASTER_OPTIONS[option]
    if option == "outputs":
        result = renderer_.render(scene, CAMERA, method="pathtrace", spp=2, **kwargs)
        assert result.method == "pathtrace" and np.isfinite(result.depth).sum() > 20
        return
    with pytest.raises(ArgumentError, match=word):
        renderer_.render(scene, CAMERA, method="pathtrace", spp=2, **kwargs)


def test_an_environment_is_seen_and_lights_under_the_path_tracer(renderer_):
    from renderer import Environment

    scene = path_scene("pbr")
    scene.lights.clear() if hasattr(scene, "lights") else None
    scene.environment = Environment(np.full((4, 8, 3), 0.5, np.float32))
    traced = renderer_.render(scene, CAMERA, method="pathtrace", spp=8, outputs="radiance,depth")
    assert np.allclose(traced.radiance[0, 0], 0.5), "rays that miss see the environment, not the background"
    assert traced.radiance[np.isfinite(traced.depth)].mean() > 0.1, "and it lights the sphere"


@pytest.mark.parametrize("method, post", [("raster", None), ("raster", "tonemap"), ("raytrace", None),
                                          ("pathtrace", None)])
def test_the_background_is_encoded_as_every_colour_is(gl_available, method, post):
    """A background of linear 0.2 under srgb=True is 124 (sRGB) whichever method
    draws it and with or without a pass over the image (the rasterizer cleared with
    the raw value, 51, unless a post pass ran)."""
    from renderer.render.offscreen import OffscreenRenderer

    scene = Scene(background=(0.2, 0.2, 0.2))
    scene.add(_quad(), material=Material(diffuse=(1, 1, 1)), matrix=np.diag([0.1, 0.1, 1.0, 1.0]))
    scene.add(PointLight(position=EYE))
    kwargs = {"post": [ToneMap(curve="clamp")]} if post else {}
    if method == "pathtrace":
        kwargs.update(spp=1)
    with OffscreenRenderer(SIZE, SIZE, samples=1, srgb=True) as r:
        image = r.render(scene, CAMERA, method=method, **kwargs)
    assert np.abs(image[0, 0, :3].astype(int) - round(_srgb(0.2) * 255)).max() <= 1, image[0, 0]


# ------------------------------------------------------------- many objects, each on a mesh of its own
def _own_meshes_scene() -> Scene:
    """Nine balls, each on a mesh of its own (drawn by the rasterizer as one
    multi-draw call from pooled buffers, renderer/gl/mesh_pool.py), over a floor that
    catches their shadows, under one directional light."""
    scene = Scene(background=CLEAR, dialect="hw3")
    for i in range(9):
        x, y = i % 3 - 1, i // 3 - 1
        scene.add(shapes.sphere(0.28, 12 + i, 8), matrix=np.array([[1, 0, 0, 0.7 * x], [0, 1, 0, 0.7 * y],
                                                                   [0, 0, 1, 0.3], [0, 0, 0, 1.0]]),
                  material=Material(diffuse=(0.3 + 0.07 * i, 0.5, 0.3), ambient=(0.1, 0.1, 0.1)), id=10 + i)
    scene.add(shapes.plane(4.0, 4.0), material=Material(**PLAIN), id=99)
    scene.add(DirectionalLight((0.4, 0.5, 1.0), (1, 1, 1)))
    return scene


def test_objects_on_meshes_of_their_own_reach_every_output_and_method(renderer_):
    """Pooled into one call, they are every output the rasterizer gives one call an
    object (colour with its shadow maps and a pass over the image, depth, distance,
    normals, ids, segmentation), bit for bit; the ray tracer and the path tracer,
    which draw from the scene's buffers whatever the meshes, cover the same pixels."""
    scene = _own_meshes_scene()
    kwargs = dict(outputs=("color",) + GEOMETRY, classes={}, shadows=True, post=[ToneMap(curve="clamp")])
    pooled = renderer_.render(scene, CAMERA, method="raster", **kwargs)
    drawer = renderer_._frames.drawer
    assert drawer.pools.generations()  # the balls went through a pool
    drawer.multi_draw = False
    try:
        alone = renderer_.render(scene, CAMERA, method="raster", **kwargs)
    finally:
        drawer.multi_draw = True
    for name in ("color",) + GEOMETRY:
        assert np.array_equal(getattr(pooled, name), getattr(alone, name), equal_nan=True), name
    covered = pooled.color[:, :, 3] > 0
    assert set(np.unique(pooled.instance[covered])) == {99, *range(10, 19)}
    balls = np.isin(pooled.instance, list(range(10, 19)))
    lit_floor = (pooled.instance == 99) & ~balls
    floor = pooled.color[lit_floor, :3].astype(int).sum(axis=1)
    assert floor.min() < floor.max()  # a directional light on a plane: one colour but where the balls shadow it
    for method, extra in (("raytrace", {}), ("pathtrace", dict(spp=2))):
        traced = renderer_.render(scene, CAMERA, method=method, **extra)
        assert (interior(covered) & ~(traced[:, :, 3] > 0)).sum() == 0, method
