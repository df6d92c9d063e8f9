"""``renderer serve SCENE``: the viewer in a browser, rendered on this machine (see
:mod:`renderer.web.server`)."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from ..viewer.keys import keys_help
from .arguments import EXIT_OK, positive_int, size
from .safety import add_untrusted_arguments, budgets_from, located


def add_serve_parser(subparsers):
    p = subparsers.add_parser(
        "serve", help="show a scene in a web browser, rendered here (for machines without a display)",
        description="Serve a page that shows a scene file and takes the mouse, wheel and keys of `renderer view`\n"
                    "(the same key table), rendering every frame here with the offscreen renderer: JPEG while\n"
                    "the view moves, PNG once it is still. Open the printed URL: every request needs its token.\n"
                    "Needs pip install 'cse167-renderer[web]'. Ctrl-C or SIGTERM stops it.",
        epilog="keys (in the page):\n" + keys_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", metavar="SCENE", help="scene file (the only one this server shows)")
    p.add_argument("--port", type=int, default=8000, metavar="N", help="TCP port (default 8000; 0: any free one)")
    p.add_argument("--host", default="127.0.0.1", metavar="ADDRESS",
                   help="address to listen on (default 127.0.0.1: this machine only; another prints a warning)")
    p.add_argument("--size", type=size, metavar="WxH", help="frame size (default: the scene's `size`, else 640x480)")
    p.add_argument("--method", choices=("raster", "raytrace", "auto", "pathtrace"), default="raster",
                   help="raster (default); raytrace: rasterize while the view moves, ray-trace it once it is still "
                        "(the course's HW3 ray tracer); auto: `renderer render`'s choice once still; pathtrace: "
                        "rasterize while it moves, then path-trace the still view in passes of 1, 4, 16 ... samples "
                        "per pixel up to --spp, each adding to the last, stopped by new input")
    p.add_argument("--spp", type=positive_int, default=None, metavar="N",
                   help="--method pathtrace: samples per pixel of the still view's last pass (default 256)")
    p.add_argument("--max-bounces", type=int, default=None, metavar="N",
                   help="--method pathtrace: scattering events a path may have (default 8; 1: direct light only)")
    p.add_argument("--controls", choices=("orbit", "course"), default="orbit",
                   help="orbit: mouse trackball, pan and zoom (default); course: the HW2 viewer's keys")
    p.add_argument("--samples", type=positive_int, default=1, metavar="N",
                   help="multisample count (default 1, as `renderer view`)")
    p.add_argument("--quality", type=positive_int, default=80, metavar="Q",
                   help="JPEG quality of the frames while the view moves, 1-100 (default 80)")
    p.add_argument("--max-views", type=positive_int, default=8, metavar="N",
                   help="tabs that may be open at once, each with its own view and renderer (default 8)")
    p.add_argument("--srgb", action="store_true", help="encode colours with the sRGB transfer function")
    p.add_argument("--shadow-resolution", type=positive_int, default=1024, metavar="N",
                   help="texels per side of each shadow map (key o; default 1024)")
    p.add_argument("--backend", choices=("egl", "osmesa"), help="OpenGL backend (default: RENDERER_GL, else egl then osmesa)")
    p.add_argument("--lenient", action="store_true",
                   help="warn about and skip unknown commands instead of failing, as the course's parser did")
    p.add_argument("--quiet", action="store_true", help="log only warnings (default: also each view opened and closed)")
    add_untrusted_arguments(p, timeout=False)
    return p


def cmd_serve(args) -> int:
    from ..errors import ArgumentError
    from ..web import require

    require("aiohttp", "web", "renderer serve")  # before the scene is read
    from ..loaders.scene_file import load_scene
    from ..web.server import ViewServer, is_loopback
    from ..web.view import check_method

    check_method(args.method)
    from ..render.pathtrace.options import DEFAULT_MAX_BOUNCES, PathOptions
    from ..web.view import DEFAULT_SPP

    if args.method != "pathtrace" and (args.spp, args.max_bounces) != (None, None):
        raise ArgumentError("--spp and --max-bounces are the path tracer's: serve with --method pathtrace")
    spp = DEFAULT_SPP if args.spp is None else args.spp
    max_bounces = DEFAULT_MAX_BOUNCES if args.max_bounces is None else args.max_bounces
    PathOptions(spp, 0, max_bounces)  # a count out of range is refused by name, before the scene is read
    if not 1 <= args.quality <= 100:
        raise ArgumentError(f"--quality must be 1 to 100, got {args.quality}")
    if not 0 <= args.port <= 65535:
        raise ArgumentError(f"--port must be 0 to 65535, got {args.port}")
    budgets = budgets_from(args)
    scene = load_scene(args.scene, lenient=args.lenient, sandbox=args.sandbox, asset_roots=args.asset_root,
                       budgets=budgets)
    server = ViewServer(scene, args.size, controls=args.controls, method=args.method, samples=args.samples,
                        srgb=args.srgb, budgets=budgets, shadow_resolution=args.shadow_resolution,
                        backend=args.backend, host=args.host, port=args.port, quality=args.quality,
                        max_views=args.max_views, name=Path(args.scene).name, spp=spp,
                        max_bounces=max_bounces)
    with located(scene, "size", applies=not args.size):  # a size the GL or the budget refuses, at its line
        server.check()
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("renderer serve: %(message)s"))
    log = logging.getLogger("renderer.web")
    log.addHandler(handler)
    log.setLevel(logging.WARNING if args.quiet else logging.INFO)
    log.propagate = False
    if not is_loopback(args.host):
        print(f"renderer serve: warning: listening on {args.host}, not only this machine: anyone who can reach it "
              "and has the URL (its token) sees the scene, and the traffic is not encrypted", file=sys.stderr)

    def started(url: str) -> None:
        print(f"renderer serve: {args.scene} at {url}", flush=True)
        print("renderer serve: open that URL in a browser; Ctrl-C stops the server", flush=True)

    try:
        signal_name = server.run(on_start=started)
    finally:
        log.removeHandler(handler)
    print(f"renderer serve: stopped ({signal_name})", file=sys.stderr, flush=True)
    return EXIT_OK
