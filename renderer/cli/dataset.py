"""``renderer dataset SCENE --views N --out DIR``: seeded random views of a scene,
their images (and depth) and a ``transforms.json`` that instant-ngp and nerfstudio
train from."""

from __future__ import annotations

from pathlib import Path

from .arguments import EXIT_FAILURE, EXIT_OK, positive_float, positive_int


def add_dataset_parser(subparsers):
    p = subparsers.add_parser(
        "dataset", help="render random views and a transforms.json (NeRF, instant-ngp, nerfstudio)",
        description="Render VIEWS views from seeded random directions about the scene's centre (uniform over a "
                    "sphere, or with --hemisphere the half above the plane across the up axis), all looking at "
                    "the centre from a radius that fits the scene, to DIR/images/0000.png ... (and "
                    "DIR/depth/0000.png with --depth), and write DIR/transforms.json with every view's "
                    "intrinsics and camera-to-world matrix. A rerun skips the views already there.")
    p.add_argument("scene", metavar="SCENE", help="scene file, or a Python scene factory module:function")
    p.add_argument("--views", type=positive_int, required=True, metavar="N", help="number of views")
    p.add_argument("--out", required=True, metavar="DIR", help="dataset folder")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0): the same seed, the same views")
    p.add_argument("--hemisphere", action="store_true", help="views from above only (about the scene's up axis)")
    p.add_argument("--min-elevation", type=float, metavar="DEG", help="lowest view elevation (degrees)")
    p.add_argument("--max-elevation", type=float, metavar="DEG", help="highest view elevation (degrees)")
    p.add_argument("--radius", type=positive_float, metavar="R", help="distance from the centre (default: fitted)")
    p.add_argument("--fovy", type=positive_float, metavar="DEG", help="vertical field of view (default: the scene's)")
    p.add_argument("--depth", action="store_true", help="also write 16-bit depth PNGs (see --depth-scale)")
    p.add_argument("--depth-scale", type=positive_float, default=1000.0, metavar="S",
                   help="depth PNG value per scene unit (default 1000)")
    p.add_argument("--outputs", metavar="NAMES",
                   help="comma-separated per-pixel outputs (default: color, and depth with --depth)")
    from .many import add_render_arguments, add_worker_arguments

    add_render_arguments(p, seed_flag="--path-seed")
    add_worker_arguments(p)
    return p


FOLDERS = {"color": "images"}  # other outputs get a folder of their own name


def cmd_dataset(args) -> int:
    import sys

    from ..io.files import check_target
    from ..loaders.nerf import write_transforms
    from ..scene.camera_paths import RandomViews
    from .many import check_frame_count, load_cli_scene, make_out_dir, render_options, run_jobs

    check_frame_count(args.views, args)  # before anything is loaded
    views = RandomViews(args.views, seed=args.seed, hemisphere=args.hemisphere, min_elevation=args.min_elevation,
                        max_elevation=args.max_elevation, radius=args.radius, fovy=args.fovy)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        from ..errors import OutputError

        raise OutputError(f"--out {out} is not a folder (a file is there); name a folder for the dataset")
    scene, (width, height) = load_cli_scene(args)
    outputs = [o.strip() for o in args.outputs.split(",") if o.strip()] if args.outputs else ["color"]
    if args.depth and "depth" not in outputs:
        outputs.append("depth")
    if "color" not in outputs:
        outputs.insert(0, "color")  # transforms.json lists images
    make_out_dir(out, "--out")
    check_target(out / "transforms.json", "transforms.json")  # a folder or a FIFO there: said before rendering
    from ..render.batch import OUTPUTS

    unknown = [o for o in outputs if o not in OUTPUTS]
    if unknown:
        from ..errors import RendererError

        raise RendererError(f"unknown output {unknown[0]!r}: this renderer writes {', '.join(OUTPUTS)}")
    names = {o: f"{FOLDERS.get(o, o)}/{{frame:04d}}{OUTPUTS[o].suffix}" for o in outputs}
    job = {"scene": args.scene, "path": views.to_dict(), "outputs": outputs,
           "output": {o: str(out / n) for o, n in names.items()}, "depth_scale": args.depth_scale,
           **render_options(args), "size": [width, height]}
    result = run_jobs([("dataset", job)], args, command="dataset")
    if not result.ok:  # a transforms.json already there (of a whole run) is left as it was
        print(f"renderer: {out / 'transforms.json'} not written: {result.failed} of {len(result)} views failed; "
              "run again to render them", file=sys.stderr)
        return EXIT_FAILURE
    there = [r.frame for r in result]
    cameras = views.cameras(scene, width / height, there)  # only the views asked for
    write_transforms(out / "transforms.json", cameras,
                     [names["color"].format(frame=i) for i in there], width, height,
                     depth_files=[names["depth"].format(frame=i) for i in there] if "depth" in outputs else None,
                     depth_scale=args.depth_scale if "depth" in outputs else None, bounds=scene.bounds())
    print(f"wrote {out / 'transforms.json'} ({len(there)} views, {width}x{height})")
    return EXIT_OK
