"""`explorer scan SCENE --at X,Y,Z [--json] [-o cloud.ply]`: one snapshot of the simulated ToF camera,
to see what the drone would see from a point (range, hazards, gas), and optionally the point cloud."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

from explorer.cli.args import dumps, int_in, output_file
from explorer.common.scan import Scan
from explorer.errors import UserError
from explorer.scene.model import Scene


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("scan", help="one 360 degree ToF snapshot of a scene from a point")
    parser.add_argument("scene", help="bundled scene name or path to a scene folder / scene.yaml")
    parser.add_argument("--at", required=True, metavar="X,Y,Z", help="sensor position, metres, world frame")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("-o", "--output", metavar="FILE.ply", type=output_file,
                        help="write the returns as a PLY point cloud")
    parser.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0, help="range-noise seed")
    parser.set_defaults(handler=scan_command)


def parse_point(text: str, scene: Scene) -> np.ndarray:
    """`X,Y,Z` -> (3,) float64, which must lie inside the scene bounds; else a UserError naming --at."""
    parts = [p.strip() for p in text.split(",")]
    try:
        if len(parts) != 3:
            raise ValueError
        point = np.array([float(p) for p in parts], dtype=np.float64)
    except ValueError:
        raise UserError(f"--at: expected three numbers X,Y,Z in metres, got {text!r}") from None
    if not np.all(np.isfinite(point)):
        raise UserError(f"--at: coordinates must be finite, got {text!r}")
    if not scene.bounds.contains(point)[0]:
        lo = ", ".join(f"{v:g}" for v in scene.bounds_min)
        hi = ", ".join(f"{v:g}" for v in scene.bounds_max)
        raise UserError(f"--at: point {text} is outside the scene bounds [{lo}] .. [{hi}]")
    return point


def scan_summary(scan: Scan, scan_time_ms: float) -> dict[str, Any]:
    """The JSON-able summary of a scan: counts, ranges (metres) and the hazards it perceived."""
    ranges = np.linalg.norm(scan.points - scan.origin.astype(np.float32), axis=1)
    return {
        "origin": [float(v) for v in scan.origin],
        "rays": int(len(scan.hit)),
        "points": int(scan.hit.sum()),
        "no_return": int((~scan.hit).sum()),
        "min_range_m": float(ranges.min()) if len(ranges) else None,
        "max_range_m": float(ranges.max()) if len(ranges) else None,
        "vision": scan.vision,
        "gas": scan.gas,
        "observations": [
            {
                "kind": o.kind,
                "value": o.value,
                "position": [round(float(v), 3) for v in o.position],
                "rays": o.rays,
            }
            for o in scan.observations
        ],
        "scan_time_ms": round(scan_time_ms, 3),
    }


def write_cloud(points: np.ndarray, path: Path) -> None:
    """Write (k, 3) points as a PLY point cloud; a path that cannot be written is a UserError on -o."""
    import open3d as o3d

    if path.suffix.lower() != ".ply":
        raise UserError(f"-o: expected a .ply file, got {str(path)!r}")
    if not path.parent.is_dir():
        raise UserError(f"-o: folder {str(path.parent)!r} does not exist")
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
    if not o3d.io.write_point_cloud(path, cloud):
        raise UserError(f"-o: could not write {str(path)!r}")


def scan_command(args: argparse.Namespace) -> int:
    from explorer.scene import load_scene
    from explorer.sim.sensor import ToFSensor

    scene = load_scene(args.scene)
    origin = parse_point(args.at, scene)
    sensor = ToFSensor(scene, seed=args.seed)
    started = time.perf_counter()
    scan = sensor.scan(origin)
    scan_time_ms = (time.perf_counter() - started) * 1e3
    summary = scan_summary(scan, scan_time_ms)
    if args.output:
        write_cloud(scan.points, Path(args.output))
        summary["output"] = str(args.output)
    if args.json:
        print(dumps(summary, indent=2))
        return 0
    print(f"scan of {scene.name} at ({', '.join(f'{v:g}' for v in origin)}): "
          f"{summary['points']} returns of {summary['rays']} rays in {scan_time_ms:.1f} ms")
    if summary["points"]:
        print(f"  range {summary['min_range_m']:.2f} .. {summary['max_range_m']:.2f} m")
    print(f"  vision {scan.vision}, gas {scan.gas}")
    for o in summary["observations"]:
        x, y, z = o["position"]
        print(f"  {o['kind']} {o['value']}: {o['rays']} rays, mean entry ({x:g}, {y:g}, {z:g})")
    if args.output:
        print(f"  wrote {args.output}")
    return 0
