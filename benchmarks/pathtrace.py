"""Our path tracer (``method="pathtrace"``) against Mitsuba 3 (``llvm_ad_rgb``).

Two scenes are described once, as plain data (:func:`cornell_box`, :func:`pbr_spheres`),
and built for both renderers (:func:`ours`, :func:`mitsuba_scene`): triangle meshes
(written as OBJ files for Mitsuba, flat-shaded on both sides), Lambertian materials,
a one-sided area light, analytic spheres, glTF materials (Mitsuba's ``principled``
BSDF, the nearest it has: its masking is separable where glTF's is height-correlated,
and its Disney diffuse has a retro-reflection term that glTF's Lambertian lacks), a
point light (Mitsuba's intensity is pi times our colour: the course's units) and a
latitude-only sky (so that the two renderers' azimuth conventions do not matter).

For each scene it reports, on this machine:

* **converged**: both at ``--reference-spp``, the PSNR between them and the RMSE
  against what the two images' own noise explains (each renderer rendered twice
  with two seeds: the difference of a pair is sqrt(2) times one image's noise);
* **samples per second** of each, after a warm-up (Mitsuba's JIT compile and our
  shader compile excluded);
* **equal time**: both for ``--seconds`` of wall time (ours with ``time_limit``, Mitsuba
  with the spp its measured rate fits in that time), RMSE against a converged
  reference (the mean of the two converged images, and each against its own).

Run it in an environment with Mitsuba::

    python -m venv --system-site-packages /tmp/mi && /tmp/mi/bin/pip install mitsuba
    apt-get install libllvm19
    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so PYTHONPATH=. \\
        /tmp/mi/bin/python benchmarks/pathtrace.py --size 64 --reference-spp 1024 --seconds 4

It writes PNGs of each image beside ``--out`` and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

# ------------------------------------------------------------------------------ the scenes, once


def quad(a, b, c, d):
    """Two triangles a b c, a c d (counter-clockwise seen from the front)."""
    return np.array([a, b, c, d], float), np.array([[0, 1, 2], [0, 2, 3]])


def cuboid(size, angle, position):
    """A box, its faces with vertices of their own (flat normals), facing out."""
    sx, sy, sz = np.asarray(size, float) / 2
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    corners = {(i, j, k): np.array([i * sx, j * sy, k * sz]) for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)}
    faces = [((1, -1, -1), (1, 1, -1), (1, 1, 1), (1, -1, 1)), ((-1, -1, 1), (-1, 1, 1), (-1, 1, -1), (-1, -1, -1)),
             ((-1, 1, -1), (-1, 1, 1), (1, 1, 1), (1, 1, -1)), ((-1, -1, 1), (-1, -1, -1), (1, -1, -1), (1, -1, 1)),
             ((-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)), ((1, -1, -1), (-1, -1, -1), (-1, 1, -1), (1, 1, -1))]
    positions, triangles = [], []
    for f in faces:
        base = len(positions)
        positions += [rot @ corners[v] + np.asarray(position, float) for v in f]
        triangles += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.array(positions), np.array(triangles)


def cornell_box() -> dict:
    """The Cornell box: a room of [-1, 1]^3 open toward the camera, red left wall, green
    right, a square light in a hole of the ceiling, two boxes."""
    white, red, green = (0.73, 0.73, 0.73), (0.63, 0.065, 0.05), (0.14, 0.45, 0.091)
    h = 0.25  # the light's half side
    meshes = [
        ("floor", *quad((-1, -1, 1), (1, -1, 1), (1, -1, -1), (-1, -1, -1)), {"diffuse": white}),
        ("back", *quad((-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1)), {"diffuse": white}),
        ("left", *quad((-1, -1, 1), (-1, -1, -1), (-1, 1, -1), (-1, 1, 1)), {"diffuse": red}),
        ("right", *quad((1, -1, -1), (1, -1, 1), (1, 1, 1), (1, 1, -1)), {"diffuse": green}),
        # the ceiling, around the light's hole (four strips), facing down
        ("ceiling1", *quad((-1, 1, -1), (1, 1, -1), (1, 1, -h), (-1, 1, -h)), {"diffuse": white}),
        ("ceiling2", *quad((-1, 1, h), (1, 1, h), (1, 1, 1), (-1, 1, 1)), {"diffuse": white}),
        ("ceiling3", *quad((-1, 1, -h), (-h, 1, -h), (-h, 1, h), (-1, 1, h)), {"diffuse": white}),
        ("ceiling4", *quad((h, 1, -h), (1, 1, -h), (1, 1, h), (h, 1, h)), {"diffuse": white}),
        ("light", *quad((-h, 1, -h), (h, 1, -h), (h, 1, h), (-h, 1, h)), {"emission": (17.0, 12.0, 4.0)}),
        ("tall", *cuboid((0.6, 1.2, 0.6), 17, (-0.35, -0.4, -0.35)), {"diffuse": white}),
        ("short", *cuboid((0.6, 0.6, 0.6), -17, (0.35, -0.7, 0.3)), {"diffuse": white}),
    ]
    return {"name": "cornell", "eye": (0, 0, 3.6), "target": (0, 0, 0), "up": (0, 1, 0), "fovy": 37.0,
            "meshes": meshes, "spheres": [], "point_lights": [], "sky": None}


def sky_image(height=64, width=128) -> np.ndarray:
    """A latitude-only sky: bright blue above, a warm horizon, dark ground (linear)."""
    v = (np.arange(height) + 0.5) / height  # top row first: v from the top
    y = np.cos(v * math.pi)  # +1 at the top
    top, horizon, ground = np.array([0.35, 0.5, 1.0]), np.array([1.2, 1.0, 0.8]), np.array([0.15, 0.12, 0.1])
    up = np.clip(y, 0, 1)[:, None] ** 0.5
    down = np.clip(-y, 0, 1)[:, None] ** 0.3
    row = np.where(y[:, None] >= 0, horizon + (top - horizon) * up, horizon + (ground - horizon) * down)
    return np.repeat(row[:, None, :], width, axis=1).astype(np.float32)


def pbr_spheres() -> dict:
    """glTF spheres (gold metal, red plastic, rough steel) on a grey floor, under a sky
    and one point light."""
    floor = quad((-4, -1, 4), (4, -1, 4), (4, -1, -4), (-4, -1, -4))
    spheres = [((-1.25, -0.4, 0), 0.6, {"base": (1.0, 0.78, 0.34), "metallic": 1.0, "roughness": 0.3}),
               ((0.0, -0.4, 0), 0.6, {"base": (0.8, 0.08, 0.05), "metallic": 0.0, "roughness": 0.4}),
               ((1.25, -0.4, 0), 0.6, {"base": (0.9, 0.9, 0.9), "metallic": 1.0, "roughness": 0.7})]
    return {"name": "pbr", "eye": (0, 0.6, 4.2), "target": (0, -0.4, 0), "up": (0, 1, 0), "fovy": 35.0,
            "meshes": [("floor", *floor, {"diffuse": (0.5, 0.5, 0.5)})], "spheres": spheres,
            "point_lights": [((2.0, 3.0, 2.5), (4.0, 4.0, 4.0))], "sky": sky_image()}


# ------------------------------------------------------------------------------ ours


def ours(desc: dict):
    from renderer import Camera, Environment, Material, Mesh, PbrMaterial, PointLight, Scene, shapes

    scene = Scene(background=(0, 0, 0))
    for name, positions, triangles, m in desc["meshes"]:
        if "emission" in m:
            material = Material(emission=m["emission"], ambient=(0, 0, 0))
        else:
            material = Material(diffuse=m["diffuse"], ambient=(0, 0, 0))
        scene.add(Mesh(positions, indices=triangles.reshape(-1)), material=material, name=name)
    for centre, radius, m in desc["spheres"]:
        matrix = np.eye(4)
        matrix[:3, 3] = centre
        scene.add(shapes.sphere(radius, 64, 32), material=PbrMaterial(base_color=m["base"], metallic=m["metallic"],
                                                                      roughness=m["roughness"]), matrix=matrix)
    for position, color in desc["point_lights"]:  # falling off as 1/d^2, as Mitsuba's
        scene.add(PointLight(position=position, color=color, attenuation=(0.0, 0.0, 1.0)))
    if desc["sky"] is not None:
        scene.environment = Environment(desc["sky"])
    camera = Camera.perspective(desc["fovy"], near=0.05, far=50.0).look_at(desc["eye"], desc["target"], desc["up"])
    return scene, camera


# ------------------------------------------------------------------------------ Mitsuba


def write_obj(path: Path, positions, triangles) -> None:
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in positions]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in triangles]
    path.write_text("\n".join(lines) + "\n")


def mitsuba_scene(desc: dict, size: int, folder: Path):
    import mitsuba as mi

    t = mi.ScalarTransform4f
    d = {"type": "scene", "integrator": {"type": "path", "max_depth": 9},  # 8 scattering events, as ours
         "sensor": {"type": "perspective", "fov": desc["fovy"], "fov_axis": "y",
                    "to_world": t().look_at(origin=list(desc["eye"]), target=list(desc["target"]), up=list(desc["up"])),
                    "sampler": {"type": "independent", "sample_count": 4},
                    "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"},
                             "pixel_format": "rgb", "component_format": "float32"}}}
    for name, positions, triangles, m in desc["meshes"]:
        path = folder / f"{desc['name']}_{name}.obj"
        write_obj(path, positions, triangles)
        shape = {"type": "obj", "filename": str(path), "face_normals": True}
        if "emission" in m:
            shape["bsdf"] = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0, 0, 0]}}
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": list(m["emission"])}}
        else:
            shape["bsdf"] = {"type": "twosided", "bsdf": {"type": "diffuse",
                                                          "reflectance": {"type": "rgb", "value": list(m["diffuse"])}}}
        d[name] = shape
    for k, (centre, radius, m) in enumerate(desc["spheres"]):
        d[f"sphere{k}"] = {"type": "sphere", "center": list(centre), "radius": radius,
                           "bsdf": {"type": "principled", "base_color": {"type": "rgb", "value": list(m["base"])},
                                    "metallic": m["metallic"], "roughness": m["roughness"], "specular": 0.5}}
    for k, (position, color) in enumerate(desc["point_lights"]):
        d[f"light{k}"] = {"type": "point", "position": list(position),
                          "intensity": {"type": "rgb", "value": [math.pi * c for c in color]}}  # our units: pi L
    if desc["sky"] is not None:
        d["sky"] = {"type": "envmap", "bitmap": mi.Bitmap(desc["sky"])}
    return mi.load_dict(d)


# ------------------------------------------------------------------------------ measuring


def psnr(a, b) -> float:
    mse = np.mean((np.clip(a, 0, 1) - np.clip(b, 0, 1)) ** 2)
    return float("inf") if mse == 0 else 10 * math.log10(1.0 / mse)


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


class Ours:
    name = "ours"

    def __init__(self, desc, size):
        from renderer.render.offscreen import OffscreenRenderer

        self.scene, self.camera = ours(desc)
        self.r = OffscreenRenderer(size, size, samples=1)

    def render(self, spp=None, seed=0, seconds=None):
        start = time.perf_counter()
        result = self.r.render(self.scene, self.camera, method="pathtrace", spp=spp, seed=seed, time_limit=seconds,
                               max_bounces=8, outputs="radiance")
        return result.radiance.astype(np.float64), result.spp, time.perf_counter() - start


class Mitsuba:
    name = "mitsuba"

    def __init__(self, desc, size, folder):
        import mitsuba as mi

        self.mi = mi
        self.scene = mitsuba_scene(desc, size, folder)

    def render(self, spp, seed=0, seconds=None):
        start = time.perf_counter()
        image = np.array(self.mi.render(self.scene, spp=int(spp), seed=seed), dtype=np.float64)[:, :, :3]
        return image, spp, time.perf_counter() - start


def save_png(path, radiance):
    from PIL import Image

    c = np.clip(radiance, 0, 1)
    c = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
    Image.fromarray(np.round(c * 255).astype(np.uint8)).save(path)


def measure(desc, size, reference_spp, seconds, out: Path, folder: Path) -> dict:
    renderers = [Ours(desc, size), Mitsuba(desc, size, folder)]
    row = {"scene": desc["name"], "size": size}
    converged = {}
    for rr in renderers:
        rr.render(4, seed=99)  # warm-up: compiles (our shader; Mitsuba's kernels)
        rr.render(4, seed=98)
        a, _, ta = rr.render(reference_spp, seed=1)
        b, _, tb = rr.render(reference_spp, seed=2)
        converged[rr.name] = (a, b)
        row[f"{rr.name}_sps"] = size * size * reference_spp / ((ta + tb) / 2)
        row[f"{rr.name}_noise"] = rmse(a, b) / math.sqrt(2)  # one converged image's noise
        save_png(out.with_name(f"{out.name}_{desc['name']}_{rr.name}.png"), (a + b) / 2)
    mo, mm = (np.add(*converged["ours"]) / 2, np.add(*converged["mitsuba"]) / 2)
    row["psnr"] = psnr(mo, mm)
    row["rmse_converged"] = rmse(mo, mm)
    # what the noise alone explains: each mean's noise is one image's over sqrt 2
    row["rmse_noise"] = math.sqrt((row["ours_noise"] ** 2 + row["mitsuba_noise"] ** 2) / 2)
    reference = (mo + mm) / 2
    for rr in renderers:
        if rr.name == "ours":
            image, spp, took = rr.render(None, seed=7, seconds=seconds)
        else:
            spp = max(1, int(round(seconds * row["mitsuba_sps"] / (size * size))))
            image, spp, took = rr.render(spp, seed=7)
        own = mo if rr.name == "ours" else mm
        row[f"{rr.name}_equal_spp"] = spp
        row[f"{rr.name}_equal_seconds"] = took
        row[f"{rr.name}_equal_rmse"] = rmse(image, reference)
        row[f"{rr.name}_equal_rmse_own"] = rmse(image, own)
        save_png(out.with_name(f"{out.name}_{desc['name']}_{rr.name}_{seconds:g}s.png"), image)
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=int, default=64)
    p.add_argument("--reference-spp", type=int, default=1024)
    p.add_argument("--seconds", type=float, default=4.0)
    p.add_argument("--scenes", default="cornell,pbr")
    p.add_argument("--out", default="benchmarks/pathtrace_out/img")
    args = p.parse_args(argv)
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    builders = {"cornell": cornell_box, "pbr": pbr_spheres}
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name in args.scenes.split(","):
            rows.append(measure(builders[name](), args.size, args.reference_spp, args.seconds, out, Path(folder)))
    print(json.dumps(rows, indent=1))
    print("\n| scene | PSNR ours vs Mitsuba (dB) | RMSE | RMSE the noise explains | samples/s ours | Mitsuba "
          "| equal time: s | ours spp | RMSE | Mitsuba spp | RMSE |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['scene']} | {r['psnr']:.1f} | {r['rmse_converged']:.4f} | {r['rmse_noise']:.4f} "
              f"| {r['ours_sps'] / 1e6:.2f} M | {r['mitsuba_sps'] / 1e6:.2f} M | {args.seconds:g} "
              f"| {r['ours_equal_spp']} | {r['ours_equal_rmse']:.4f} | {r['mitsuba_equal_spp']} "
              f"| {r['mitsuba_equal_rmse']:.4f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
