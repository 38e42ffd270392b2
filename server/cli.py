"""`explorer serve`: the mission console in one process (uvicorn + the viser 3D server + the mission
runner thread). Both servers bind to loopback by default; on any other address the mutating
endpoints need a token (printed here, or taken from EXPLORER_TOKEN). The server provides this command
to the `explorer` command line through the `explorer.commands` entry point; the heavy server modules
are imported only when it runs, so that `explorer --help` stays quick."""

from __future__ import annotations

import argparse
from pathlib import Path

from explorer.cli.args import int_in, output_tree
from explorer.errors import UserError

SHUTDOWN_GRACE_S = 3  # how long open requests (live event streams) may finish after Ctrl+C / SIGTERM


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("serve", help="run the browser mission console (REST API, live 3D view)",
                              description=__doc__)
    p.add_argument("--host", default="127.0.0.1", help="address to bind both servers to (default 127.0.0.1)")
    p.add_argument("--port", type=int_in(1, 65535), default=8000, help="console / REST API port (default 8000)")
    p.add_argument("--viser-port", type=int_in(1, 65535), default=8080, help="3D view port (default 8080)")
    p.add_argument("--scene", default="mine", help="the scene shown first (default mine)")
    p.add_argument("--allowed-host", dest="allowed_hosts", action="append", default=[], metavar="NAME",
                   help="a host name browsers may use for this server besides its addresses, localhost and "
                        "the machine's name (repeatable)")
    p.add_argument("--bench-dir", type=Path, default=None,
                   help="results stores for the Bench page (default: the data dir's bench/)")
    p.add_argument("--data-dir", type=output_tree, default="out/console",
                   help="records, mission files, uploaded scenes and caches (default out/console)")
    p.set_defaults(handler=run_serve)


def run_serve(args: argparse.Namespace) -> int:
    import socket
    import sys

    import uvicorn
    import viser
    from pydantic import ValidationError

    from server.app import StoppingServer, create_app
    from server.scene3d import Scene3D
    from server.scene_catalog import SceneCatalog
    from server.settings import is_loopback, make_settings

    for label, port in (("--port", args.port), ("--viser-port", args.viser_port)):
        with socket.socket() as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn does: TIME_WAIT is fine
            try:
                probe.bind((args.host, port))
            except OSError as exc:
                why = exc.strerror or exc
                raise UserError(f"{label} {port}: cannot listen on {args.host}:{port} ({why})") from None
    try:
        settings = make_settings(host=args.host, port=args.port, viser_port=args.viser_port,
                                 data_dir=args.data_dir, default_scene=args.scene,
                                 allowed_hosts=tuple(args.allowed_hosts), bench_dir=args.bench_dir)
    except ValidationError as exc:
        raise UserError("; ".join(e["msg"] for e in exc.errors())) from None
    try:
        settings.ensure_dirs()
    except OSError as exc:
        raise UserError(f"--data-dir {args.data_dir}: {exc.strerror or exc}") from None
    from explorer.common import disk_cache

    disk_cache.configure(settings.cache_dir, settings.max_cache_bytes)  # not ~/.cache: the data dir
    catalog = SceneCatalog(settings.uploads_dir, settings.cache_dir, settings.max_upload_bytes,
                           settings.max_cache_bytes)
    scene = catalog.load(args.scene)  # a clear error now rather than a broken page later

    viser_server = viser.ViserServer(host=settings.host, port=settings.viser_port, label="Mine Explorer",
                                     verbose=False)
    scene3d = Scene3D(viser_server, read_only=not is_loopback(settings.host))  # viser takes no token
    scene3d.begin(scene)
    app = create_app(settings, scene3d=scene3d, warm_scene=True)
    sys.setswitchinterval(0.001)  # hand the GIL to request threads often while the mission computes
    shown_host = "127.0.0.1" if settings.host in ("0.0.0.0", "::") else settings.host
    print(f"Mine Explorer console: http://{shown_host}:{settings.port}/  "
          f"(3D view on port {settings.viser_port})")
    if settings.token:
        print(f"API token (mutating endpoints): {settings.token}")
    print("Press Ctrl+C to stop.", flush=True)
    try:
        config = uvicorn.Config(app, host=settings.host, port=settings.port, log_level="warning",
                                timeout_graceful_shutdown=SHUTDOWN_GRACE_S)
        StoppingServer(config, app.state.console.stopping).run()
    finally:
        viser_server.stop()
    return 0

