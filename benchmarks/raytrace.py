#!/usr/bin/env python
"""The ray tracer (``--method raytrace``) against a CPU reference on the same
machine: Intel Embree (through ``embreex``, ``pip install embreex`` or
``pip install '.[benchmark]'``) answering the same rays, with the same Whitted
recursion (primary rays, one shadow ray per light where the light adds
something, mirror rays weighted by the specular colour, up to ``maxdepth``) done
in numpy, wavefront style. Both trace one ray per pixel centre.

    python benchmarks/raytrace.py                        # scene7 (the dragon), 640x480
    python benchmarks/raytrace.py SCENE.test --repeats 5
    python benchmarks/raytrace.py --shadows              # also: the rasterizer's shadow-map cost
    python benchmarks/raytrace.py --json                 # ends with a line RESULT {...} (benchmarks/run.py)

Prints the BVH build time (ours: numpy; Embree's own), the trace time (ours:
the compute shader on the GL, scene buffers cached; Embree: its queries plus
the numpy shading), rays per second (the reference's count of rays, which is the
same recursion) and the ratios, and how far the two images agree. Not a unit
test: run it on demand. Embree handles triangles only, so the reference refuses
scenes with spheres.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from renderer.loaders.scene_file import load_scene  # noqa: E402
from renderer.render.frame import setup_frame  # noqa: E402
from renderer.render.offscreen import OffscreenRenderer  # noqa: E402
from renderer.render.raytrace.buffers import (DEFAULT_MAXDEPTH, ELLIPSOID, RAY_OFFSET, ray_camera,  # noqa: E402
                                             scene_buffers)

DEFAULT_SCENE = ROOT.parent / "shared" / "cse167x" / "hw3" / "hw3-submissionscenes" / "scene7.test"


def camera_rays(camera, width, height):
    """The compute shader's primary rays (raytrace.comp camera_ray), in float64."""
    j, i = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    ndc = np.stack([2 * j / width - 1, 1 - 2 * i / height], -1)
    sx, sy, ox, oy = camera.lens
    e = camera.eye_to_world
    if camera.orthographic:
        o_eye = np.concatenate([(ndc - [ox, oy]) * [sx, sy], np.zeros(ndc.shape[:2] + (1,))], -1)
        d_eye = np.broadcast_to([0.0, 0.0, -1.0], o_eye.shape)
    else:
        d_eye = np.concatenate([(ndc + [ox, oy]) * [sx, sy], -np.ones(ndc.shape[:2] + (1,))], -1)
        o_eye = np.zeros_like(d_eye)
    o = o_eye.reshape(-1, 3) @ e[:3, :3].T + e[:3, 3]
    d = d_eye.reshape(-1, 3) @ e[:3, :3].T
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


def embree_trace(buffers, frame, width, height, maxdepth):
    """The reference: (image (H, W, 3) uint8, rays traced, build seconds, trace seconds)."""
    from embreex import rtcore_scene
    from embreex.mesh_construction import TriangleMesh

    prim = buffers.primitives.astype(np.float64)
    kinds = buffers.primitives[:, 3, 0].view(np.int32)
    if (kinds == ELLIPSOID).any():
        raise SystemExit("the Embree reference handles triangles only; this scene has spheres")
    v0, e1, e2 = prim[:, 0, :3], prim[:, 1, :3], prim[:, 2, :3]
    materials = buffers.materials.astype(np.float64)
    mat = buffers.primitives[:, 3, 1].view(np.int32)
    normals = buffers.normals[:, :, :3].astype(np.float64)
    start = time.perf_counter()
    scene = rtcore_scene.EmbreeScene()
    TriangleMesh(scene, np.stack([v0, v0 + e1, v0 + e2], 1).astype(np.float32))
    scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))  # commits the scene (builds its BVH)
    build = time.perf_counter() - start

    lights = []
    for placed in frame.lights:
        h = placed.world_homogeneous()
        lights.append((h, np.asarray(placed.light.color), np.asarray(placed.light.attenuation)))
    start, start_cpu = time.perf_counter(), time.process_time()
    o, d = camera_rays(ray_camera(frame.view, frame.projection), width, height)
    pixel = np.arange(len(o))
    color = np.zeros((len(o), 3))
    weight = np.ones((len(o), 3))
    rays = 0
    for depth in range(maxdepth + 1):
        if len(o) == 0:
            break
        hit = scene.run(o.astype(np.float32), d.astype(np.float32), output=1)
        rays += len(o)
        k = hit["primID"]
        ok = k >= 0
        o, d, pixel, weight, k = o[ok], d[ok], pixel[ok], weight[ok], k[ok]
        t = hit["tfar"][ok].astype(np.float64)
        u, v = hit["u"][ok].astype(np.float64), hit["v"][ok].astype(np.float64)
        p = o + t[:, None] * d
        n = (1 - u - v)[:, None] * normals[k, 0] + u[:, None] * normals[k, 1] + v[:, None] * normals[k, 2]
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        flip = (np.cross(e1[k], e2[k]) * d).sum(1) > 0
        n[flip] *= -1
        m = materials[mat[k]]
        ambient, shininess, diffuse, specular, emission = m[:, 0, :3], m[:, 0, 3:], m[:, 1, :3], m[:, 2, :3], m[:, 3, :3]
        local = ambient + emission
        for h, rgb, (kc, kl, kq) in lights:
            if h[3] == 0:
                to = np.broadcast_to(h[:3] / np.linalg.norm(h[:3]), p.shape)
                dist = np.full(len(p), np.inf)
                att = np.ones((len(p), 1))
            else:
                vec = h[:3] / h[3] - p
                dist = np.linalg.norm(vec, axis=1)
                to = vec / dist[:, None]
                att = 1 / (kc + kl * dist + kq * dist * dist)[:, None]
            half = to - d
            half /= np.linalg.norm(half, axis=1, keepdims=True)
            n_l = np.maximum((n * to).sum(1, keepdims=True), 0)
            n_h = np.maximum((n * half).sum(1, keepdims=True), 0)
            term = att * rgb * (diffuse * n_l + specular * np.where(shininess == 0, 1.0, n_h ** shininess))
            need = np.nonzero(term.max(1) > 0)[0]
            if len(need):
                reach = np.where(np.isinf(dist[need]), 1e30, dist[need] - RAY_OFFSET)
                shadow = scene.run((p[need] + RAY_OFFSET * to[need]).astype(np.float32), to[need].astype(np.float32),
                                   dists=reach.astype(np.float32))
                rays += len(need)
                lit = need[shadow < 0]
                local[lit] += term[lit]
        color[pixel] += weight * local
        weight = weight * specular
        keep = weight.max(1) > 0
        r = d - 2 * (d * n).sum(1, keepdims=True) * n
        o, d, pixel, weight = (p + RAY_OFFSET * r)[keep], r[keep], pixel[keep], weight[keep]
    trace = time.perf_counter() - start
    trace_cpu = time.process_time() - start_cpu
    image = np.floor(np.clip(color, 0, 1) * 255).astype(np.uint8).reshape(height, width, 3)
    return image, rays, build, trace, trace_cpu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", nargs="?", default=str(DEFAULT_SCENE), help="an HW3 scene file (default: scene7)")
    parser.add_argument("--repeats", type=int, default=3, help="traces of each, the median counts (default 3)")
    parser.add_argument("--shadows", action="store_true", help="also time the rasterizer with and without shadows")
    parser.add_argument("--json", action="store_true", help="end with a line RESULT {...} of the numbers")
    args = parser.parse_args(argv)

    start = time.perf_counter()
    scene = load_scene(args.scene)
    parse = time.perf_counter() - start
    width, height = scene.size or (640, 480)
    maxdepth = DEFAULT_MAXDEPTH if scene.maxdepth is None else scene.maxdepth
    frame = setup_frame(scene, None, width / height)
    builds = []
    for _ in range(args.repeats):
        buffers = scene_buffers(frame.drawables)
        builds.append(buffers.bvh_seconds)
    bvh = statistics.median(builds)
    print(f"{Path(args.scene).name}: {width}x{height}, maxdepth {maxdepth}, {buffers.triangle_count} triangles, "
          f"{buffers.ellipsoid_count} ellipsoids, {len(frame.lights)} lights; parsed in {parse:.2f} s")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"CPU: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average {load:.1f} "
          "(timings are wall clock: other work on the machine slows both sides)")

    with OffscreenRenderer(width, height, samples=1) as r:
        print(f"GL: {r.info['renderer']}; {r.info['version']}")
        start = time.perf_counter()
        ours = r.render(scene, method="raytrace")
        first = time.perf_counter() - start
        times, cpu = [], []
        for _ in range(args.repeats):
            start, start_cpu = time.perf_counter(), time.process_time()
            r.render(scene, method="raytrace")
            times.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)  # llvmpipe's threads are this process's
        trace, trace_cpu = statistics.median(times), statistics.median(cpu)
        if args.shadows:
            shadow_times = {}
            saved = [(p.light, getattr(p.light, "position", None), getattr(p.light, "direction", None))
                     for p in frame.lights]
            for shadows in (False, True, "moving"):
                r.render(scene, method="raster", shadows=bool(shadows))
                samples = []
                for k in range(args.repeats):
                    if shadows == "moving":  # every light moves a little: every map is drawn again
                        for placed in frame.lights:
                            light = placed.light
                            if hasattr(light, "position"):
                                light.position = tuple(np.add(light.position, (1e-3, 0, 0)))
                            else:
                                light.direction = tuple(np.add(light.direction, (1e-3, 0, 0)))
                    start = time.perf_counter()
                    r.render(scene, method="raster", shadows=bool(shadows))
                    samples.append(time.perf_counter() - start)
                shadow_times[shadows] = statistics.median(samples)
            for light, position, direction in saved:  # as the file says, for the reference below
                if position is not None:
                    light.position = position
                if direction is not None:
                    light.direction = direction

    try:
        ref, rays, embree_build, embree_trace_s, embree_cpu = embree_trace(buffers, frame, width, height, maxdepth)
    except ImportError:
        ref = None
        print("embreex is not installed (pip install embreex): no CPU reference")
    print(f"ours:   BVH build {bvh:.3f} s (numpy, {buffers.bvh.node_count} nodes, depth {buffers.bvh.depth}); "
          f"first render {first:.2f} s (compile, buffers, trace); trace {trace:.3f} s, {trace_cpu:.3f} CPU s "
          f"(median of {args.repeats})")
    if ref is not None:
        print(f"embree: BVH build {embree_build:.3f} s; trace {embree_trace_s:.3f} s, {embree_cpu:.3f} CPU s "
              f"(Embree queries + numpy shading); {rays:,} rays")
        print(f"rays per second: ours {rays / trace / 1e6:.2f} M ({rays / trace_cpu / 1e6:.2f} M per CPU second), "
              f"embree {rays / embree_trace_s / 1e6:.2f} M ({rays / embree_cpu / 1e6:.2f} M per CPU second)")
        print(f"ratios (embree / ours): trace {embree_trace_s / trace:.2f}x wall, {embree_cpu / trace_cpu:.2f}x CPU; "
              f"BVH build {embree_build / bvh:.2f}x")
        agree = (np.abs(ours[:, :, :3].astype(int) - ref.astype(int)).max(axis=2) <= 2).mean()
        print(f"images agree on {agree:.4%} of pixels within 2 levels")
    if args.json:
        result = {"scene": str(args.scene), "width": width, "height": height, "maxdepth": maxdepth,
                  "triangles": buffers.triangle_count, "repeats": args.repeats, "bvh_s": bvh, "first_s": first,
                  "trace_s": trace, "trace_cpu_s": trace_cpu, "embree": ref is not None}
        if ref is not None:
            result.update({"rays": rays, "embree_bvh_s": embree_build, "embree_trace_s": embree_trace_s,
                           "embree_cpu_s": embree_cpu, "ours_rays_per_s": rays / trace,
                           "embree_rays_per_s": rays / embree_trace_s, "agree": float(agree)})
        print("RESULT " + json.dumps(result), flush=True)
    if args.shadows:
        off, on, moving = shadow_times[False], shadow_times[True], shadow_times["moving"]
        print(f"rasterized: {off * 1000:.1f} ms without shadows, {on * 1000:.1f} ms with shadow maps "
              f"(cached: lights and geometry still, {on / off:.2f}x), {moving * 1000:.1f} ms with every "
              f"map drawn again (lights moving, {moving / off:.2f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
