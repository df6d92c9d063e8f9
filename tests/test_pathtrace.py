"""The path tracer (issue 23) against independent expectations.

* **White furnace**: a Lambertian sphere of albedo 0.8 in a uniform environment of
  radiance 1 is 0.8 at every pixel it covers (it is convex: it sees only the
  environment), within noise that falls as 1/sqrt(spp).
* **GGX furnace**: metallic glTF spheres of base colour 1 (F = 1) in the same
  environment are, at each pixel, the BRDF's directional albedo
  E(mu) = integral of D V_s (N.L) dL at mu = N.V, integrated here in numpy over the
  hemisphere and averaged over each pixel's area (the exact sphere, hit by numpy
  rays through 4x4 points of the pixel).
* **Emitters**: an emissive quad seen directly is its emission; a Lambertian floor
  under an emissive square facing it is lit by the square's form factor (the
  closed form for a point under a rectangle's corner, four times), and not at all by
  its back.
* **Delta lights**: a convex glTF (and a Lambertian course) sphere under one point,
  spot or directional light, with no environment, is what the rasterizer draws
  (the same pi in the light's units), up to noise and 8-bit rounding.
* **Seeds**: the same seed gives the same bytes, another seed independent noise.
* **Outputs**: depth, distance, normals, ids and classes are the rasterizer's
  geometry pass (equal, exactly); radiance's coverage is the geometry's; colour is
  the radiance encoded; albedo is the material's base colour.

Tolerances are worked out from the noise itself: two renders with different seeds
give the per-pixel noise (their difference over sqrt 2), against which the error of
their mean is measured. Images are small (24 to 48 pixels) to keep the file fast.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderer import (Camera, DirectionalLight, Environment, Material, Mesh, PbrMaterial, PointLight, Scene,
                      SpotLight, shapes)
from renderer.errors import ArgumentError, ArgumentTypeError

from conftest import no_gl

EYE = (0.0, 0.0, 4.0)


def camera(fovy=40.0) -> Camera:
    return Camera.perspective(fovy, near=0.5, far=20.0).look_at(EYE, (0, 0, 0), (0, 1, 0))


@pytest.fixture(scope="module")
def r(gl_available):
    from renderer.render.offscreen import OffscreenRenderer

    renderer = OffscreenRenderer(32, 32, samples=1)
    if renderer.ctx.version_code < 430:
        renderer.close()
        no_gl("path tracing needs OpenGL 4.3 compute shaders")
    yield renderer
    renderer.close()


def sized(width, height):
    from renderer.render.offscreen import OffscreenRenderer

    return OffscreenRenderer(width, height, samples=1)


def uniform_environment(value=1.0) -> Environment:
    return Environment(np.full((8, 16, 3), value, np.float32), background=True)


def pixel_rays(cam: Camera, width: int, height: int, sub: int = 4):
    """Rays through sub x sub points of every pixel, as pathtrace.comp makes them:
    origins (3,), directions (H, W, sub*sub, 3)."""
    p = cam.projection_matrix(width / height)
    eye_to_world = np.linalg.inv(cam.view)
    offsets = (np.arange(sub) + 0.5) / sub
    px = np.arange(width)[:, None] + offsets[None, :]  # (W, sub)
    py = np.arange(height)[:, None] + offsets[None, :]
    ndc_x = 2 * px / width - 1
    ndc_y = 1 - 2 * py / height
    dx = ((ndc_x + p[0, 2]) / p[0, 0])[None, :, None, :]  # (1, W, 1, sub)
    dy = ((ndc_y + p[1, 2]) / p[1, 1])[:, None, :, None]  # (H, 1, sub, 1)
    d = np.stack(np.broadcast_arrays(dx, dy, -np.ones_like(dx * dy)), axis=-1).reshape(height, width, sub * sub, 3)
    d = d @ eye_to_world[:3, :3].T
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return eye_to_world[:3, 3], d


def sphere_cosines(origin, dirs, centre, radius):
    """N.V where each ray hits the sphere, NaN where it misses."""
    oc = origin - np.asarray(centre, float)
    b = dirs @ oc
    c = oc @ oc - radius * radius
    disc = b * b - c
    t = -b - np.sqrt(np.where(disc >= 0, disc, np.nan))
    hit = origin + t[..., None] * dirs
    n = (hit - centre) / radius
    return np.einsum("...k,...k->...", n, -dirs)


def directional_albedo(mu: np.ndarray, roughness: float, steps: int = 500) -> np.ndarray:
    """E(mu) = int D V_s cos_l dL of glTF's specular BRDF with F = 1 (metallic, base
    colour 1), alpha = roughness^2 as brdf.glsl has it, by the midpoint rule over
    (theta_l, phi_l) on the hemisphere (phi symmetric about V's plane)."""
    alpha = max(roughness * roughness, 1e-3)
    a2 = alpha * alpha
    theta = (np.arange(steps) + 0.5) * (math.pi / 2) / steps
    phi = (np.arange(2 * steps) + 0.5) * math.pi / (2 * steps)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    lx, ly, lz = st * np.cos(phi)[None, :], st * np.sin(phi)[None, :], np.broadcast_to(ct, (steps, 2 * steps))
    out = []
    for m in np.atleast_1d(mu):
        vx, vz = math.sqrt(max(0.0, 1 - m * m)), m
        hx, hy, hz = lx + vx, ly, lz + vz
        hn = np.sqrt(hx * hx + hy * hy + hz * hz)
        nh = hz / hn
        d = a2 / (math.pi * (nh * nh * (a2 - 1) + 1) ** 2)
        nl, nv = lz, max(m, 1e-4)
        gv = nl * np.sqrt(nv * nv * (1 - a2) + a2)
        gl = nv * np.sqrt(nl * nl * (1 - a2) + a2)
        vis = 0.5 / (gv + gl)
        integrand = d * vis * nl * st  # dL = sin(theta) dtheta dphi
        out.append(2 * integrand.sum() * (math.pi / 2 / steps) * (math.pi / (2 * steps)))
    return np.array(out)


def eroded(mask: np.ndarray, steps: int = 2) -> np.ndarray:
    """Pixels at least ``steps`` pixels (8-neighbourhood) from the mask's edge and from
    the image's: a pixel's samples cover its whole area, where the rasterizer's
    coverage is of its centre."""
    out = mask.copy()
    for _ in range(steps):
        padded = np.pad(out, 1, constant_values=False)
        out = np.ones_like(out)
        for dy in (0, 1, 2):
            for dx in (0, 1, 2):
                out &= padded[dy:dy + mask.shape[0], dx:dx + mask.shape[1]]
    return out


def two_seeds(renderer, scene, cam, spp, **kw):
    """The radiance at seeds 0 and 1 (spp each): their mean and the noise of that
    mean per pixel (its standard deviation over the image's pixels)."""
    a = renderer.render(scene, cam, method="pathtrace", spp=spp, seed=0, outputs="radiance", **kw).radiance
    b = renderer.render(scene, cam, method="pathtrace", spp=spp, seed=1, outputs="radiance", **kw).radiance
    return a.astype(np.float64), b.astype(np.float64)


def check_within_noise(a, b, expected, mask, what):
    """The mean of the two renders agrees with ``expected`` on ``mask``: the mean error
    within 4 standard errors, the per-pixel RMS error within 1.5 times the noise (the
    noise of the mean: |a - b| / 2 has the same spread). Returns the noise."""
    mean = (a + b) / 2
    noise = np.sqrt(np.mean(((a - b)[mask] / 2) ** 2))
    error = (mean - expected)[mask]
    n = error.size
    assert abs(error.mean()) <= 4 * noise / math.sqrt(n) + 2e-4, (what, error.mean(), noise)
    assert math.sqrt(np.mean(error ** 2)) <= 1.5 * noise + 2e-4, (what, math.sqrt(np.mean(error ** 2)), noise)
    return noise


# ---------------------------------------------------------------------------------- furnaces
def test_white_furnace_a_lambertian_sphere_is_its_albedo_within_noise_that_falls_as_one_over_root_spp(r):
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 24, 12), material=Material(diffuse=(0.8, 0.8, 0.8), ambient=(0.3, 0.3, 0.3)))
    scene.environment = uniform_environment(1.0)
    cam = camera(35)
    origin, dirs = pixel_rays(cam, 32, 32)
    covered = np.isfinite(sphere_cosines(origin, dirs, (0, 0, 0), 1.0)).all(axis=-1)
    from test_compose import interior

    outside = interior(~np.isfinite(sphere_cosines(origin, dirs, (0, 0, 0), 1.0)).any(axis=-1))  # a pixel away
    assert covered.sum() > 300
    a, b = two_seeds(r, scene, cam, 128)  # 256 spp together
    noise_256 = check_within_noise(a, b, 0.8, covered[..., None].repeat(3, -1), "furnace at 256 spp")
    assert noise_256 < 0.02  # measured 0.009 (MIS of the environment and the cosine lobe)
    # the environment seen directly is its radiance, exactly (every sample of an uncovered pixel)
    assert np.allclose(a[outside], 1.0, atol=1e-6)
    # noise falls as 1 / sqrt(spp): 16 spp each is 4 times the noise of 256 each... measured at 32 vs 128
    c, d = two_seeds(r, scene, cam, 32)
    noise_64 = check_within_noise(c, d, 0.8, covered[..., None].repeat(3, -1), "furnace at 64 spp")
    assert 1.6 <= noise_64 / noise_256 <= 2.5, (noise_64, noise_256)


@pytest.mark.parametrize("material", ["course", "pbr"])
def test_white_furnace_holds_at_one_bounce_and_at_eight(r, material):
    """Convex: one scattering event gives all of it; more bounces add nothing. With
    max_bounces=0 only the environment seen directly remains (the sphere is black)."""
    m = (Material(diffuse=(0.5, 0.5, 0.5)) if material == "course"
         else PbrMaterial(base_color=(1, 1, 1), metallic=1.0, roughness=0.6))
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 24, 12), material=m)
    scene.environment = uniform_environment(1.0)
    cam = camera(35)
    origin, dirs = pixel_rays(cam, 32, 32)
    covered = np.isfinite(sphere_cosines(origin, dirs, (0, 0, 0), 1.0)).all(axis=-1)
    one = r.render(scene, cam, method="pathtrace", spp=16, max_bounces=1, outputs="radiance").radiance
    eight = r.render(scene, cam, method="pathtrace", spp=16, max_bounces=8, outputs="radiance").radiance
    assert np.array_equal(one, eight), "a convex object's paths end after one bounce"
    none = r.render(scene, cam, method="pathtrace", spp=4, max_bounces=0, outputs="radiance").radiance
    assert np.all(none[covered] == 0.0)


@pytest.mark.parametrize("roughness", [0.3, 0.8])
def test_ggx_furnace_metallic_spheres_are_the_brdfs_directional_albedo(gl_available, roughness):
    """A metallic sphere of base colour 1 in a uniform environment (alone: two would
    see each other): each pixel is E(N.V) averaged over the pixel, E integrated in numpy."""
    size = 24
    cam = Camera.perspective(30, near=0.5, far=20.0).look_at((0, 0, 4.5), (0, 0, 0), (0, 1, 0))
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 24, 12), material=PbrMaterial(base_color=(1, 1, 1), metallic=1.0,
                                                               roughness=roughness))
    scene.environment = uniform_environment(1.0)
    origin, dirs = pixel_rays(cam, size, size)
    mu = sphere_cosines(origin, dirs, (0, 0, 0), 1.0)
    mask = np.isfinite(mu).all(axis=-1)
    mask[mask] &= np.min(mu[mask], axis=-1) > 0.15
    table_mu = np.linspace(0.1, 1.0, 46)
    table = directional_albedo(table_mu, roughness)
    expected = np.interp(np.where(np.isfinite(mu), mu, 1.0), table_mu, table).mean(axis=-1)
    assert mask.sum() > 150
    # not trivial: rough metal reflects well under 1 (roughness 0.8: 0.56 to 0.8; 0.3: 0.88 to 0.99)
    assert expected[mask].min() < 0.96
    with sized(size, size) as rr:
        a, b = two_seeds(rr, scene, cam, 128)
    check_within_noise(a, b, expected[..., None], mask[..., None].repeat(3, -1), "GGX furnace at 256 spp")


# ---------------------------------------------------------------------------------- emitters
def _quad(size=1.0, z=0.0, flip=False) -> Mesh:
    s = size
    indices = [0, 2, 1, 0, 3, 2] if flip else [0, 1, 2, 0, 2, 3]
    return Mesh([(-s, -s, z), (s, -s, z), (s, s, z), (-s, s, z)], indices=indices)


@pytest.mark.parametrize("kind", ["course", "pbr"])
def test_an_emissive_quad_seen_directly_is_its_emission(r, kind):
    emission = (0.3, 2.5, 0.9)  # radiance, unclamped
    material = (Material(emission=emission, ambient=(0.5, 0.5, 0.5)) if kind == "course"
                else PbrMaterial(emissive=emission, base_color=(0, 0, 0), metallic=0.0))
    scene = Scene(background=(0.1, 0.2, 0.3))
    scene.add(_quad(0.8), material=material)
    result = r.render(scene, camera(), method="pathtrace", spp=8, outputs="radiance,color,depth")
    inside = np.isfinite(result.depth)
    from test_compose import interior

    inner = interior(inside)
    assert inner.sum() > 50
    assert np.allclose(result.radiance[inner], emission, rtol=1e-6)
    corners = ~np.isfinite(result.depth)
    corners[1:-1, 1:-1] = False
    assert np.allclose(result.radiance[corners & ~inside], (0.1, 0.2, 0.3), atol=1e-6), "the background colour"
    assert tuple(result.color[16, 16, :3]) == (round(0.3 * 255), 255, round(0.9 * 255))


def _corner_form_factor(x, y):
    """The form factor from a point to a parallel rectangle x by y (in units of the
    height) whose corner is straight above it."""
    a, b = x / math.sqrt(1 + x * x), y / math.sqrt(1 + y * y)
    return (a * math.atan(y / math.sqrt(1 + x * x)) + b * math.atan(x / math.sqrt(1 + y * y))) / (2 * math.pi)


@pytest.mark.parametrize("sided", ["front", "back", "double"])
def test_an_emissive_square_lights_a_floor_by_its_form_factor(gl_available, sided):
    """A square of side 2 and radiance Le at height 1, facing down, over a white
    Lambertian floor: the floor right under its centre has radiance
    kd Le F (F the form factor, 4 corner rectangles of 1 x 1), by next-event
    estimation and BSDF sampling combined. Turned to face up it lights the floor just
    the same: an open mesh shows (and so emits from) both faces, and so does a
    double-sided one."""
    le, kd = 3.0, 0.7
    floor = Mesh([(-4, 0, -4), (4, 0, 4), (4, 0, -4), (-4, 0, 4)], indices=[0, 3, 1, 0, 1, 2])
    down = np.array([[1, 0, 0, 0], [0, 0, -1, 1], [0, 1, 0, 0], [0, 0, 0, 1.0]])  # the quad's +z to -y, at y = 1
    light = Material(emission=(le, le, le), double_sided=True if sided == "double" else None)
    scene = Scene(background=(0, 0, 0))
    scene.add(floor, material=Material(diffuse=(kd, kd, kd)))
    emitter = _quad(1.0, flip=sided != "front")
    scene.add(emitter, material=light, matrix=down)
    cam = Camera.perspective(20, near=0.05, far=20.0).look_at((0, 0.5, 0.0001), (0, 0, 0), (0, 0, -1))  # down at the floor
    with sized(16, 16) as rr:
        a, b = two_seeds(rr, scene, cam, 64, max_bounces=1)
    centre = ((a + b) / 2)[6:10, 6:10].mean()
    f = 4 * _corner_form_factor(1.0, 1.0)
    # the pixels see floor points up to 0.09 from the centre, where F changes by under 1 %
    assert centre == pytest.approx(kd * le * f, rel=0.02), (centre, kd * le * f)


# ---------------------------------------------------------------------------------- delta lights
def light_of(kind: str, scale: float):
    """One light of each kind; ``scale`` keeps the brightest pixel under 1 (the
    rasterizer clamps each sample, the path tracer the mean of its samples, so the
    two differ only where nothing saturates)."""
    if kind == "point":
        return PointLight(position=(2.0, 2.5, 4.0), color=(0.9 * scale, 0.8 * scale, 0.7 * scale))
    if kind == "directional":
        return DirectionalLight(direction=(1.0, 1.0, 2.0), color=(0.8 * scale,) * 3)
    return SpotLight(position=(1.0, 1.0, 5.0), direction=(-0.2, -0.2, -1.0), cutoff=20.0, exponent=4.0,
                     color=(scale,) * 3, attenuation=(1.0, 0.05, 0.0))


LIGHTS = ("point", "directional", "spot")


@pytest.mark.parametrize("light", LIGHTS)
@pytest.mark.parametrize("material", ["pbr", "pbr metal", "lambert"])
def test_direct_light_from_one_light_is_the_rasterizers(r, light, material):
    m = {"pbr": PbrMaterial(base_color=(0.8, 0.5, 0.3), metallic=0.0, roughness=0.5),
         "pbr metal": PbrMaterial(base_color=(0.9, 0.8, 0.5), metallic=1.0, roughness=0.35),
         "lambert": Material(diffuse=(0.6, 0.7, 0.8), ambient=(0, 0, 0))}[material]
    scene = Scene(background=(0, 0, 0))
    # finely tessellated: the rasterizer's interpolated normals, the exact sphere's to 1e-4 (the path
    # tracer hits the sphere itself); a narrow highlight shows the facets of a coarse one
    scene.add(shapes.sphere(1.0, 256, 128), material=m)
    metal = material == "pbr metal"  # a narrow highlight: dimmer, and more samples for its mean over a pixel
    scene.add(light_of(light, 0.08 if metal else 1.0))
    cam = camera(35)
    with sized(128, 128) as fine:  # 4 x 4 rasterized samples per pixel: the path tracer's box filter
        raster = fine.render(scene, cam, method="raster", shadows=False)[:, :, :3].astype(np.float64)
    raster = raster.reshape(32, 4, 32, 4, 3).mean(axis=(1, 3))
    result = r.render(scene, cam, method="pathtrace", spp=256 if metal else 32, outputs="radiance,color,depth")
    origin, dirs = pixel_rays(cam, 32, 32)
    full = np.isfinite(sphere_cosines(origin, dirs, (0, 0, 0), 1.0)).all(axis=-1)
    from test_compose import interior

    inner = interior(full)  # the rasterized sphere is 48 x 24 facets: its outline differs
    assert inner.sum() > 200
    expected = raster[inner] / 255.0
    traced = np.clip(result.radiance[inner], 0, 1)
    difference = np.abs(traced - expected)
    # 8-bit rounding (0.5 level), 16 raster samples against 32 random points of the pixel (the
    # highlight's gradient), the facets' interpolated normals against the exact sphere
    assert np.percentile(difference, 99) <= 2.5 / 255, np.percentile(difference, 99) * 255
    assert difference.mean() <= 0.5 / 255
    assert traced.max() > 0.2 and raster.max() < 250, "lit, and not saturated"


# ---------------------------------------------------------------------------------- glTF maps
def _srgb_decode(c):
    c = np.asarray(c, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _mapped_quad(texcoords1=None, flip_u=False, normals=None) -> Mesh:
    """The quad [-1, 1]^2 at z = 0 facing +z, u = (x + 1) / 2 (or 1 - that), v = (y + 1) / 2."""
    uv = [(0, 0), (1, 0), (1, 1), (0, 1)]
    if flip_u:
        uv = [(1 - u, v) for u, v in uv]
    return Mesh([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], indices=[0, 1, 2, 0, 2, 3], texcoords=uv,
                texcoords1=texcoords1, normals=normals)


def texel_pixels(cam, size, n, uv_of=lambda x, y: ((x + 1) / 2, (y + 1) / 2)):
    """For each pixel, the (row, column) of the image's n x n texel that all 4 x 4 of its
    sample points (and its neighbours') see on the quad (v = 0 the image's bottom row), and where that holds:
    there, nearest filtering makes each sample the same texel."""
    origin, dirs = pixel_rays(cam, size, size)
    t = -origin[2] / dirs[..., 2]
    hit = origin + t[..., None] * dirs
    u, v = uv_of(hit[..., 0], hit[..., 1])
    inside = (u > 0) & (u < 1) & (v > 0) & (v < 1)
    col, row = np.floor(u * n).astype(int), n - 1 - np.floor(v * n).astype(int)
    same = inside.all(-1) & (col == col[..., :1]).all(-1) & (row == row[..., :1]).all(-1)
    same &= eroded(same, 1)  # and its neighbours': the whole pixel, not only the 4 x 4 points, sees it
    return np.clip(row[..., 0], 0, n - 1), np.clip(col[..., 0], 0, n - 1), same


def _maps(seed=7, n=4):
    from renderer import Texture

    rng = np.random.default_rng(seed)
    base = rng.integers(40, 230, (n, n, 3), dtype=np.uint8)
    mr = np.zeros((n, n, 3), np.uint8)
    mr[..., 1] = rng.integers(60, 255, (n, n))   # green: roughness
    mr[..., 2] = rng.choice([0, 255], (n, n))    # blue: metallic, half the texels metal
    emissive = rng.integers(0, 256, (n, n, 3), dtype=np.uint8)
    textures = dict(base=Texture(base, filter="nearest", srgb=True), mr=Texture(mr, filter="nearest"),
                    emissive=Texture(emissive, filter="nearest", srgb=True))
    return (base, mr, emissive), textures


def test_a_textured_glTF_quad_is_path_traced_as_the_rasterizer_draws_its_direct_light(r):
    """A quad with a base colour map (sRGB), a metallic-roughness map (blue metallic:
    half the texels metal; green roughness) and an emissive map (sRGB), 4 x 4 texels,
    nearest: at every pixel whose samples all see one texel, the path tracer's albedo is
    the factor times the sRGB-decoded texel (the formula, exactly but for GL's decode),
    its radiance with no light but the emission is the emissive factor times its decoded
    texel, and under a directional light it is the rasterizer's direct light (4 x 4
    rasterized samples a pixel) within rounding. Rules out maps ignored, sampled upside
    down, sRGB left encoded, and metallic and roughness swapped (blue and green differ)."""
    from renderer import TextureInput

    (base, mr, emissive), t = _maps()
    factor, glow = (0.9, 0.8, 1.0, 1.0), (0.3, 0.2, 0.25)
    material = PbrMaterial(base_color=factor, metallic=1.0, roughness=1.0, base_color_texture=t["base"],
                           metallic_roughness_texture=t["mr"], emissive=glow, emissive_texture=t["emissive"])
    scene = Scene(background=(0, 0, 0))
    scene.add(_mapped_quad(), material=material)
    cam = camera(40)
    row, col, same = texel_pixels(cam, 32, 4)
    assert same.sum() > 150, same.sum()
    dark = r.render(scene, cam, method="pathtrace", spp=4, outputs="radiance,albedo")
    assert np.allclose(dark.albedo[same], np.array(factor[:3]) * _srgb_decode(base[row, col])[same], atol=2e-3)
    assert np.allclose(dark.radiance[same], np.array(glow) * _srgb_decode(emissive[row, col])[same], atol=2e-3)
    scene.add(DirectionalLight(direction=(0.3, 0.4, 1.0), color=(0.55, 0.55, 0.55)))
    with sized(128, 128) as fine:
        raster = fine.render(scene, cam, method="raster", shadows=False)[:, :, :3].astype(np.float64)
    raster = raster.reshape(32, 4, 32, 4, 3).mean(axis=(1, 3)) / 255.0
    traced = np.clip(r.render(scene, cam, method="pathtrace", spp=64, outputs="radiance").radiance, 0, 1)
    difference = np.abs(traced[same] - raster[same])
    assert raster[same].max() < 0.98 and raster[same].max() > 0.3, "lit, and not saturated"
    assert np.percentile(difference, 99) <= 3 / 255, np.percentile(difference, 99) * 255
    assert difference.mean() <= 0.7 / 255, difference.mean() * 255
    # texture-coordinate set 1: the same map on set 1 of a mesh whose set 0 is turned
    moved = PbrMaterial(base_color=factor, metallic=0.0, base_color_texture=TextureInput(t["base"], 1))
    scene = Scene(background=(0, 0, 0))
    scene.add(_mapped_quad(texcoords1=[(0, 0), (1, 0), (1, 1), (0, 1)], flip_u=True), material=moved)
    albedo = r.render(scene, cam, method="pathtrace", spp=2, outputs="albedo").albedo
    assert np.allclose(albedo[same], np.array(factor[:3]) * _srgb_decode(base[row, col])[same], atol=2e-3)


@pytest.mark.parametrize("flip_u", [False, True])
def test_a_normal_mapped_quad_is_shaded_with_the_normal_tilted_as_by_hand(r, flip_u):
    """A constant tangent-space normal t = (0.6, 0, 0.8) (x scaled by normal_scale 0.5)
    on the quad facing +z: in the triangle's frame (T the direction of increasing u: +x,
    or -x where u runs the other way; B +y; N +z) the shading normal is
    normalize(0.3 T + 0.8 N). The same quad without the map but with that vertex normal
    is drawn the same (to noise), and differently from the untilted quad; the rasterizer
    (whose frame comes from screen derivatives) agrees. Rules out the map ignored, the
    frame's tangent turned the wrong way, and normal_scale ignored."""
    from renderer import Texture

    encoded = np.round((np.array([0.6, 0.0, 0.8]) + 1) / 2 * 255).astype(np.uint8)
    normal_map = Texture(np.broadcast_to(encoded, (2, 2, 3)).copy(), filter="nearest")
    decoded = encoded / 255.0 * 2 - 1
    tangent = np.array([-1.0 if flip_u else 1.0, 0, 0])
    n = 0.5 * decoded[0] * tangent + 0.5 * decoded[1] * np.array([0, 1.0, 0]) + decoded[2] * np.array([0, 0, 1.0])
    n /= np.linalg.norm(n)
    light = DirectionalLight(direction=(-1.0, 0.2, 1.0), color=(0.8, 0.8, 0.8))

    def render(mesh, **maps):
        scene = Scene(background=(0, 0, 0))
        scene.add(mesh, material=PbrMaterial(base_color=(0.8, 0.8, 0.8), metallic=0.0, roughness=0.8,
                                             normal_scale=0.5, **maps))
        scene.add(light)
        return scene

    cam = camera(40)
    _, _, same = texel_pixels(cam, 32, 1)
    mapped = render(_mapped_quad(flip_u=flip_u), normal_texture=normal_map)
    by_hand = render(_mapped_quad(flip_u=flip_u, normals=[tuple(n)] * 4))
    flat = render(_mapped_quad(flip_u=flip_u))
    a = r.render(mapped, cam, method="pathtrace", spp=16, outputs="radiance").radiance[same]
    b = r.render(by_hand, cam, method="pathtrace", spp=16, outputs="radiance").radiance[same]
    c = r.render(flat, cam, method="pathtrace", spp=16, outputs="radiance").radiance[same]
    assert np.abs(a - b).max() <= 2e-3, np.abs(a - b).max()
    # the light is toward -x: tilting toward +x darkens, toward -x brightens, by a lot
    assert abs(a.mean() - c.mean()) > 0.05, (a.mean(), c.mean())
    assert (a.mean() > c.mean()) == flip_u
    raster = r.render(mapped, cam, method="raster", shadows=False)[:, :, :3][same] / 255.0
    assert np.abs(np.clip(a, 0, 1) - raster).mean() <= 1.5 / 255


def test_a_quad_masked_by_its_base_colour_map_is_cut_out(r):
    """alpha MASK with the base colour map's alpha 0 in the left half and 1 in the
    right (cutoff 0.5): camera rays pass the left half (the floor behind shows, with its
    own albedo), and shadow rays too (the floor behind is lit through it)."""
    from renderer import Texture

    image = np.zeros((2, 2, 4), np.uint8)
    image[..., :3] = 200
    image[:, 1, 3] = 255
    leaf = PbrMaterial(base_color=(1, 1, 1), metallic=0.0, alpha_mode="mask",
                       base_color_texture=Texture(image, filter="nearest", srgb=True))
    floor_colour = (0.2, 0.5, 0.9)
    scene = Scene(background=(0, 0, 0))
    scene.add(_mapped_quad(), material=leaf)
    scene.add(_quad(3.0, -1.0), material=Material(diffuse=floor_colour))
    scene.add(DirectionalLight(direction=(0, 0, 1), color=(1, 1, 1)))
    cam = camera(40)
    row, col, same = texel_pixels(cam, 32, 2)
    result = r.render(scene, cam, method="pathtrace", spp=4, max_bounces=1, outputs="albedo,radiance,depth")
    cut, kept = same & (col == 0), same & (col == 1)
    assert cut.sum() > 50 and kept.sum() > 50
    assert np.allclose(result.albedo[cut], floor_colour, atol=1e-5), "the floor shows through the cut-out"
    assert np.allclose(result.albedo[kept], _srgb_decode(200), atol=2e-3), "the kept half is the leaf"
    assert np.allclose(result.depth[kept], 4.0, atol=0.05) and np.allclose(result.depth[cut], 5.0, atol=0.05)
    # lit head-on through the hole (direct light only): the floor's diffuse (1/pi x pi), not its shadow
    assert np.allclose(result.radiance[cut], floor_colour, atol=1e-3)


def test_a_render_texture_in_a_glTF_slot_is_refused_by_both_ray_methods_by_name(r):
    """The traced shaders sample textures as they are: a render texture (drawn first by
    the rasterizer only) in a map is refused naming the slot and the node."""
    from renderer import RenderTexture

    monitor = RenderTexture(camera(), 8, 8, scene=Scene(background=(1, 0, 0)))
    scene = Scene(background=(0, 0, 0))
    scene.add(_mapped_quad(), material=PbrMaterial(emissive=(1, 1, 1), emissive_texture=monitor), name="screen")
    for method in ("pathtrace", "raytrace"):
        with pytest.raises(ArgumentError, match=r"emissive_texture \(a render texture.*\(node 'screen'\)"):
            r.render(scene, camera(), method=method)


# ---------------------------------------------------------------------------------- thin lens
def _spread(radiance) -> float:
    """The variance along x (pixels^2) of an image's luminance about its centroid."""
    w = radiance.astype(np.float64).sum(-1)
    x = np.arange(w.shape[1]) + 0.5
    cx = (w.sum(0) * x).sum() / w.sum()
    return float((w.sum(0) * (x - cx) ** 2).sum() / w.sum())


@pytest.mark.parametrize("depth, expected_blur", [(2.5, True), (4.0, False)])
def test_a_thin_lens_blurs_off_focus_to_the_circle_of_confusion_and_keeps_the_focus_sharp(gl_available, depth,
                                                                                          expected_blur):
    """A tiny emissive square (side s) at distance d from a lens of diameter A focused
    at f = 4 (the look_at centre's distance): its image is the square convolved with a
    uniform disc of diameter c = A |d - f| / d on the focus plane, c H / (2 f tan(fovy/2))
    pixels; a disc of diameter D has variance D^2 / 16 along x, a square s^2 / 12, the
    pixel's box 1 / 12: so the measured variance gives D. In focus (d = f) the image
    spreads as the pinhole's."""
    size, fovy, aperture, side = 48, 40.0, 0.8, 0.12
    scene = Scene(background=(0, 0, 0))
    scene.add(_quad(side / 2, 4.0 - depth), material=Material(emission=(1, 1, 1), diffuse=(0, 0, 0)))
    lens = Camera.perspective(fovy, near=0.5, far=20.0, aperture=aperture).look_at(EYE, (0, 0, 0), (0, 1, 0))
    assert lens.focal_distance == pytest.approx(4.0)
    per_unit = size / (2 * math.tan(math.radians(fovy / 2)))  # pixels per unit at distance 1
    with sized(size, size) as rr:
        blurred = rr.render(scene, lens, method="pathtrace", spp=128, max_bounces=0, outputs="radiance").radiance
        pinhole = rr.render(scene, camera(fovy), method="pathtrace", spp=128, max_bounces=0,
                            outputs="radiance").radiance
    square = side * per_unit / depth
    assert _spread(pinhole) < square ** 2 / 12 + 0.5, "the pinhole's image is the square's"
    coc = aperture * abs(depth - 4.0) / depth * per_unit / 4.0
    if expected_blur:
        # smooth over pixels: the box filter adds 1/12 (a pixel-sized image, the pinhole's, is not smooth)
        measured = 4 * math.sqrt(max(_spread(blurred) - square ** 2 / 12 - 1 / 12, 0.0))
        assert coc > 6
        assert measured == pytest.approx(coc, rel=0.05), (measured, coc)
    else:
        assert abs(_spread(blurred) - _spread(pinhole)) < 0.05, (_spread(blurred), _spread(pinhole))
    area = square ** 2  # pixels; 128 samples each: over 1000 hits in all, a few per cent of noise
    assert blurred.sum() / 3 == pytest.approx(area, rel=0.12) and pinhole.sum() / 3 == pytest.approx(area, rel=0.12)


def test_a_lens_is_checked_recorded_and_refused_by_the_pinhole_methods_by_name(r):
    from renderer.scene.camera_paths import camera_from_dict, camera_to_dict

    for bad in (dict(aperture=-0.1), dict(aperture="wide"), dict(focus_distance=0.0), dict(focus_distance=-2)):
        with pytest.raises((ArgumentError, ArgumentTypeError)):
            Camera.perspective(40, **bad)
    with pytest.raises(ArgumentError, match="orthographic"):
        Camera("orthographic", aperture=0.1)
    lens = Camera.perspective(40, near=0.5, far=20.0, aperture=0.3, focus_distance=2.5).look_at(EYE, (0, 0, 0),
                                                                                                (0, 1, 0))
    again = camera_from_dict(camera_to_dict(lens))
    assert (again.aperture, again.focus_distance) == (0.3, 2.5)
    rebuilt = Camera.from_record(lens.record(16, 16))
    assert (rebuilt.aperture, rebuilt.focus_distance, rebuilt.focal_distance) == (0.3, 2.5, 2.5)
    with pytest.raises(ArgumentError):
        camera_from_dict({"eye": [0, 0, 4], "center": [0, 0, 0], "aperture": -1})
    assert Camera.perspective(40).focal_distance == 1.0
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 12, 6), material=Material(diffuse=(0.5, 0.5, 0.5)))
    for method in ("raytrace", "raster"):
        with pytest.raises(ArgumentError, match=rf"method '{method}' cannot draw: camera aperture"):
            r.render(scene, lens, method=method)
    assert r.render(scene, lens, method="pathtrace", spp=1).shape[:2] == (32, 32)


# ---------------------------------------------------------------------------------- seeds, outputs
def test_the_same_seed_gives_the_same_bytes_and_another_seed_independent_noise(r):
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 24, 12), material=Material(diffuse=(0.8, 0.8, 0.8)))
    scene.add(_quad(3.0, -1.5), material=PbrMaterial(base_color=(0.5, 0.6, 0.7), metallic=0.0, roughness=0.7))
    scene.environment = uniform_environment(0.7)
    cam = camera(50)
    shots = {s: r.render(scene, cam, method="pathtrace", spp=4, seed=s, outputs="radiance,color")
             for s in (0, 1, 2)}
    again = r.render(scene, cam, method="pathtrace", spp=4, seed=0, outputs="radiance,color")
    assert again.radiance.tobytes() == shots[0].radiance.tobytes()
    assert again.color.tobytes() == shots[0].color.tobytes()
    reference = r.render(scene, cam, method="pathtrace", spp=64, seed=3, outputs="radiance").radiance
    noise = {s: (shots[s].radiance - reference).reshape(-1).astype(np.float64) for s in shots}
    assert not np.array_equal(shots[0].radiance, shots[1].radiance)
    for s, t in ((0, 1), (1, 2), (0, 2)):
        corr = np.corrcoef(noise[s], noise[t])[0, 1]
        # independent: the reference's own noise (4/64 of the variance) correlates them by about 0.06;
        # a seed that only shifts the samples (3 of 4 shared) would give 0.75
        assert abs(corr) < 0.2, (s, t, corr)


def test_a_frame_accumulated_in_steps_has_the_bytes_of_one_traced_at_once(r):
    """accumulate(): passes added in several calls, with a rasterized frame and a
    ray-traced one between them, give render(spp=N)'s bytes; another path-traced
    frame takes the sums, and the first can then go no further."""
    from renderer.errors import RendererError

    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 24, 12), material=Material(diffuse=(0.8, 0.8, 0.8)))
    scene.environment = uniform_environment(0.7)
    cam = camera(50)
    once = r.render(scene, cam, method="pathtrace", spp=6, seed=5, channels=3)
    frame = r.accumulate(scene, cam, seed=5, channels=3)
    assert frame.done == 0 and frame.valid
    assert frame.advance(1) == 1
    one = frame.color()
    r.render(scene, cam, channels=3)
    r.render(scene, cam, method="raytrace")
    frame.advance(2)
    frame.color()
    assert frame.advance(3) == 6
    assert frame.color().tobytes() == once.tobytes()
    assert not np.array_equal(one, once)
    r.render(scene, cam, method="pathtrace", spp=1, seed=5)
    assert not frame.valid
    with pytest.raises(RendererError, match="another path-traced frame"):
        frame.advance(1)
    with pytest.raises(ArgumentError, match="takes no spp"):
        r.accumulate(scene, cam, spp=4)
    with pytest.raises(ArgumentError, match="wireframe"):
        r.accumulate(scene, cam, wireframe=True)


def test_outputs_of_a_path_traced_frame_agree_with_the_rasterizers(r):
    scene = Scene(background=(0.2, 0.3, 0.4, 0.0))  # transparent: alpha is coverage
    a = scene.add(shapes.sphere(0.8, 24, 12), material=Material(diffuse=(0.8, 0.2, 0.1)), name="ball", id=5,
                  matrix=np.array([[1, 0, 0, -0.6], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    scene.add(_quad(0.7), material=PbrMaterial(base_color=(0.1, 0.6, 0.3), metallic=0.0), name="card",
              matrix=np.array([[1, 0, 0, 0.8], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1.0]]))
    scene.add(PointLight(position=(0, 3, 4)))
    names = ("color", "depth", "distance", "normals", "instance", "segmentation", "radiance", "albedo")
    classes = {"ball": 1, "card": 2}
    traced = r.render(scene, camera(), method="pathtrace", spp=16, outputs=names, classes=classes,
                      normal_space="world")
    raster = r.render(scene, camera(), method="raster", outputs=names[:6], classes=classes, normal_space="world")
    assert traced.method == "pathtrace" and traced.spp == 16
    for name in ("depth", "distance", "normals", "instance", "segmentation"):
        assert np.array_equal(traced[name], raster[name], equal_nan=True), name
    assert set(np.unique(traced.instance)) == {-1, 5, 6}
    covered = np.isfinite(raster.depth)
    inner, outer = eroded(covered), eroded(~covered)
    alpha = traced.color[:, :, 3]
    assert np.all(alpha[inner] == 255) and np.all(alpha[outer] == 0)
    assert inner.sum() > 100 and outer.sum() > 100
    # colour is the radiance, straight, clamped and rounded
    straight = traced.radiance[inner] / (alpha[inner, None] / 255.0)
    assert np.abs(np.round(np.clip(straight, 0, 1) * 255) - traced.color[inner, :3]).max() <= 1
    assert np.allclose(traced.radiance[outer], 0.0)
    # albedo: the base colour of what the pixel shows
    ball, card = eroded(raster.instance == 5), eroded(raster.instance == 6)
    assert ball.sum() > 20 and card.sum() > 20
    assert np.allclose(traced.albedo[ball], (0.8, 0.2, 0.1), atol=1e-5)
    assert np.allclose(traced.albedo[card], (0.1, 0.6, 0.3), atol=1e-5)


def test_path_tracer_options_are_checked_and_raster_outputs_refused(r):
    scene = Scene()
    scene.add(shapes.sphere(1.0, 12, 6), material=Material(diffuse=(1, 1, 1)))
    for kwargs, word in ((dict(spp=0), "spp"), (dict(spp=2.5), "spp"), (dict(seed=-1), "seed"),
                         (dict(max_bounces=-1), "max_bounces"), (dict(time_limit=0), "time_limit"),
                         (dict(denoise="yes"), "denoise")):
        with pytest.raises((ArgumentError, ArgumentTypeError), match=word):
            r.render(scene, camera(), method="pathtrace", **kwargs)
    with pytest.raises(ArgumentError, match="pathtrace"):
        r.render(scene, camera(), method="raster", spp=4)
    with pytest.raises(ArgumentError, match="radiance"):
        r.render(scene, camera(), method="raster", outputs="color,radiance")
    r.render(scene, camera(), method="auto")
    assert r.last_method == "raster", "auto never path-traces"


def test_progress_and_a_time_limit(r):
    scene = Scene()
    scene.add(shapes.sphere(1.0, 12, 6), material=Material(diffuse=(1, 1, 1)))
    scene.environment = uniform_environment(1.0)
    seen = []
    r.render(scene, camera(), method="pathtrace", spp=5, progress=lambda done, total: seen.append((done, total)))
    assert seen == [(k, 5) for k in range(1, 6)]
    seen.clear()
    result = r.render(scene, camera(), method="pathtrace", time_limit=0.3, outputs="radiance",
                      progress=lambda done, total: seen.append((done, total)))
    assert result.spp == len(seen) >= 1 and all(total is None for _, total in seen)
    assert result.seconds <= 0.3 + result.seconds / result.spp + 0.05, "no pass is started that the limit cuts"
    capped = r.render(scene, camera(), method="pathtrace", time_limit=30.0, spp=3, outputs="radiance")
    assert capped.spp == 3


def test_denoise_needs_the_extra_or_denoises(r, monkeypatch):
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(1.0, 24, 12), material=Material(diffuse=(0.8, 0.8, 0.8)))
    scene.environment = uniform_environment(1.0)
    try:
        import pyoidn  # noqa: F401
    except ImportError:
        with pytest.raises(Exception, match=r"cse167-renderer\[denoise\]"):
            r.render(scene, camera(), method="pathtrace", spp=2, denoise=True)
        return
    noisy = r.render(scene, camera(), method="pathtrace", spp=2, outputs="radiance,depth").radiance
    clean = r.render(scene, camera(), method="pathtrace", spp=2, denoise=True, outputs="radiance,depth")
    inner = np.isfinite(clean.depth)
    assert np.abs(clean.radiance[inner] - 0.8).mean() < 0.5 * np.abs(noisy[inner] - 0.8).mean()
    import sys

    monkeypatch.setitem(sys.modules, "pyoidn", None)  # as if it were not installed
    with pytest.raises(Exception, match=r"cse167-renderer\[denoise\]"):
        r.render(scene, camera(), method="pathtrace", spp=2, denoise=True)


# ---------------------------------------------------------------------------------- command line and jobs
HW3 = ("size 24 16\ncamera 0 0 4 0 0 0 0 1 0 40\npoint 2 3 4 1 1 1\nambient 0 0 0\ndiffuse 0.8 0.4 0.2\n"
       "sphere 0 0 0 1\n")


def test_renderer_render_path_traces_with_its_flags_and_writes_radiance_and_albedo(gl_available, tmp_path):
    from renderer.cli import main

    (tmp_path / "ball.txt").write_text(HW3)
    out = tmp_path / "ball.png"
    assert main(["render", str(tmp_path / "ball.txt"), "-o", str(out), "--method", "pathtrace", "--spp", "4",
                 "--seed", "3", "--max-bounces", "2", "--outputs", "depth"]) == 0
    radiance = np.load(tmp_path / "ball.radiance.npy")
    albedo = np.load(tmp_path / "ball.albedo.npy")
    depth = np.load(tmp_path / "ball.depth.npy")
    assert radiance.shape == (16, 24, 3) and radiance.dtype == np.float32
    assert np.allclose(albedo[8, 12], (0.8, 0.4, 0.2), atol=1e-5) and np.isfinite(depth[8, 12])
    from PIL import Image

    with Image.open(out) as im:
        image = np.asarray(im.convert("RGB")).astype(int)
    assert np.abs(image[8, 12] - np.round(np.clip(radiance[8, 12], 0, 1) * 255)).max() <= 1
    # the same seed, the same bytes, through the command line too
    again = tmp_path / "again.png"
    assert main(["render", str(tmp_path / "ball.txt"), "-o", str(again), "--method", "pathtrace", "--spp", "4",
                 "--seed", "3", "--max-bounces", "2"]) == 0
    assert np.load(tmp_path / "again.radiance.npy").tobytes() == radiance.tobytes()
    # the path tracer's flags without the method: an error before anything is written
    assert main(["render", str(tmp_path / "ball.txt"), "-o", str(tmp_path / "no.png"), "--spp", "4"]) != 0
    assert not (tmp_path / "no.png").exists()


def test_jobs_path_trace_with_the_same_options(gl_available, tmp_path):
    from renderer.render.batch import JobError, normalize_job as check_job, render_many

    (tmp_path / "ball.txt").write_text(HW3)
    job = {"scene": str(tmp_path / "ball.txt"), "method": "pathtrace", "spp": 4, "seed": 3, "max_bounces": 2,
           "outputs": ["color", "radiance", "albedo", "instance"], "output": str(tmp_path / "f.png")}
    results = render_many([job], workers=1)
    assert all(not getattr(res, "error", None) for res in results), results
    radiance = np.load(tmp_path / "f.radiance.npy")
    with pytest.raises(JobError, match="spp"):
        check_job({"scene": str(tmp_path / "ball.txt"), "spp": 4}, 0)
    with pytest.raises(JobError, match="radiance"):
        check_job({"scene": str(tmp_path / "ball.txt"), "outputs": ["radiance"]}, 0)
    from renderer.cli import main

    assert main(["render", str(tmp_path / "ball.txt"), "-o", str(tmp_path / "one.png"), "--method", "pathtrace",
                 "--spp", "4", "--seed", "3", "--max-bounces", "2"]) == 0
    assert np.load(tmp_path / "one.radiance.npy").tobytes() == radiance.tobytes(), "a job renders as the CLI does"


def test_the_path_tracer_specialised_to_the_scene_traces_what_the_general_program_does(make_renderer, monkeypatch):
    """gl/pathtrace.py compiles out what a scene lacks (gl/compute.py's trace_features,
    as the ray tracer does): the radiance of a scene of each kind of material and of
    each of its objects alone is the general program's, bit for bit."""
    from renderer import Texture
    from renderer.gl import pathtrace as gl_pathtrace

    def quad(x0, x1, y0, y1, z, **extra):
        return Mesh([(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)], indices=[0, 1, 2, 0, 2, 3], **extra)

    image = np.random.default_rng(5).integers(0, 256, (4, 4, 3), dtype=np.uint8)
    objects = [
        (shapes.sphere(0.5), Material(diffuse=(0.5, 0.2, 0.1), specular=(0.3, 0.3, 0.3), shininess=30)),
        (quad(0.2, 1.5, -1.2, 0.0, -0.8, texcoords=[(0, 0), (1, 0), (1, 1), (0, 1)]),
         Material(diffuse=(0.8, 0.8, 0.8), texture=Texture(image, filter="nearest"), illumination="phong")),
        (quad(-0.6, 0.6, 0.2, 1.2, 0.6), PbrMaterial(base_color=(0.2, 0.6, 0.9, 0.5), roughness=0.5, alpha_mode="blend")),
        (quad(-1.5, 1.5, 1.3, 1.6, -0.5), Material(emission=(2.0, 1.5, 1.0), diffuse=(0, 0, 0))),
    ]
    camera = Camera.perspective(50).look_at((0.3, 0.4, 3.5), (0, 0, 0), (0, 1, 0))

    def scene_of(chosen):
        scene = Scene(background=(0.1, 0.1, 0.2))
        for mesh, material in chosen:
            scene.add(mesh, material=material)
        scene.add(PointLight(position=(2, 3, 4), color=(0.8, 0.8, 0.8)))
        return scene

    scenes = [scene_of(objects)] + [scene_of([o]) for o in objects]

    def trace(r, s):
        return r.render(s, camera, method="pathtrace", spp=4, seed=3, outputs="radiance").radiance

    r = make_renderer(48, 36)
    specialised = [trace(r, s) for s in scenes]
    monkeypatch.setattr(gl_pathtrace, "trace_features", lambda buffers: {})
    r.close()
    r = make_renderer(48, 36)
    general = [trace(r, s) for s in scenes]
    for a, b in zip(specialised, general):
        assert (a.max(axis=2) > 0.05).mean() > 0.05  # something is lit
        np.testing.assert_array_equal(a, b)
