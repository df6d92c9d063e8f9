"""``renderer turntable SCENE --frames N``: numbered PNGs of an orbit about the
scene's centre, and optionally a video of them (MP4 or GIF)."""

from __future__ import annotations

from pathlib import Path

from .arguments import EXIT_FAILURE, EXIT_OK, positive_float, positive_int

FRAME_NAME = "frame_{frame:04d}.png"


def add_turntable_parser(subparsers):
    p = subparsers.add_parser(
        "turntable", help="render an orbit about the scene's centre to numbered PNGs, and a video",
        description="Render FRAMES views on a circle about the scene's centre (about its camera's up axis), "
                    "every one looking at the centre, to DIR/frame_0000.png ..., and with --video stream "
                    "them into an MP4 (H.264, through imageio-ffmpeg) or a GIF (Pillow). Elevation and radius "
                    "are fitted to the scene's bounds unless given. A rerun skips the frames already there.")
    p.add_argument("scene", metavar="SCENE", help="scene file, or a Python scene factory module:function")
    p.add_argument("--frames", type=positive_int, default=36, metavar="N", help="frames in one turn (default 36)")
    p.add_argument("--out-dir", metavar="DIR", help="folder for the frames (default: SCENE's name + _turntable)")
    p.add_argument("--video", metavar="OUT.mp4|OUT.gif", help="also write the frames as a video")
    p.add_argument("--fps", type=positive_float, default=30.0, help="video frame rate (default 30)")
    p.add_argument("--elevation", type=float, metavar="DEG",
                   help="degrees above the plane across the up axis (default: fitted, 15 to 35)")
    p.add_argument("--radius", type=positive_float, metavar="R",
                   help="distance from the centre (default: the bounding sphere fills the view)")
    p.add_argument("--azimuth", type=float, metavar="DEG", help="azimuth of frame 0 (default: the scene camera's)")
    p.add_argument("--turns", type=float, default=1.0, help="turns over the frames (default 1; negative: clockwise)")
    p.add_argument("--fovy", type=positive_float, metavar="DEG", help="vertical field of view (default: the scene's)")
    from .many import add_render_arguments, add_worker_arguments

    add_render_arguments(p)
    add_worker_arguments(p)
    return p


def cmd_turntable(args) -> int:
    from ..errors import RendererError
    from ..io.video import VideoWriter, check_video
    from ..scene.camera_paths import Orbit
    from .many import check_frame_count, load_cli_scene, make_out_dir, render_options, run_jobs
    from .safety import terminations_raise

    check_frame_count(args.frames, args)  # before anything is loaded
    orbit = Orbit(args.frames, elevation=args.elevation, radius=args.radius, azimuth=args.azimuth, turns=args.turns,
                  fovy=args.fovy)
    video = None
    if args.video:
        if Path(args.video).suffix.lower() not in (".mp4", ".gif"):
            raise RendererError(f"--video must name an .mp4 or a .gif file, got {Path(args.video).name}")
        video, _ = check_video(args.video, args.fps)  # a folder, a FIFO, a missing folder: said now
    scene, (width, height) = load_cli_scene(args)
    if video is not None:
        if video.suffix.lower() == ".mp4" and (width % 2 or height % 2):
            raise RendererError(f"an MP4 needs an even width and height, got {width}x{height}; use --size")
        if video.suffix.lower() == ".mp4":
            from ..io.video import _imageio_ffmpeg

            _imageio_ffmpeg()  # before rendering: say now that the encoder is missing
    out_dir = Path(args.out_dir) if args.out_dir else Path(Path(args.scene.split(":")[-1]).stem + "_turntable")
    make_out_dir(out_dir, "--out-dir")
    job = {"scene": args.scene, "path": orbit.to_dict(), "output": str(out_dir / FRAME_NAME),
           **render_options(args), "size": [width, height]}
    result = run_jobs([("turntable", job)], args, command="turntable")
    if not result.ok:
        return EXIT_FAILURE
    if video is not None:
        from PIL import Image
        import numpy as np

        from ..io.files import open_file

        with terminations_raise():  # the partial video has a name: SIGTERM removes it
            with VideoWriter(video, fps=args.fps) as writer:
                for r in result:  # in frame order, one image in memory at a time
                    with open_file(r.files["color"], "frame") as f, Image.open(f) as im:
                        writer.write(np.asarray(im.convert("RGB")))
        print(f"wrote {video} ({writer.frames} frames, {width}x{height}, {args.fps:g} fps)")
    return EXIT_OK
