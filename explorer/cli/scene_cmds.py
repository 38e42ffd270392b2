"""`explorer scenes` and `explorer scene info|preview|mesh|generate`: look at, export and make scenes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import yaml

from explorer.cli.args import dumps, int_in, number_in, output_file, output_folder
from explorer.errors import UserError
from explorer.scene import list_scenes, load_scene, resolve_scene_path
from explorer.scene.format import NAME_PATTERN
from explorer.scene.generator import SIZES, generate_scene, write_scene
from explorer.scene.model import Scene


def register(subparsers: argparse._SubParsersAction) -> None:
    scenes = subparsers.add_parser("scenes", help="list the bundled scenes and the corpus (corpus:NAME)")
    scenes.add_argument("--json", action="store_true", help="print the names and descriptions as JSON")
    scenes.set_defaults(handler=cmd_scenes)

    scene = subparsers.add_parser("scene", help="inspect, preview, export or generate a scene")
    sub = scene.add_subparsers(dest="scene_command", metavar="SUBCOMMAND")
    scene.set_defaults(handler=lambda args: _help(scene))

    info = sub.add_parser("info", help="bounds, hazards, presets and ground-truth volumes of a scene")
    info.add_argument("scene", metavar="SCENE", help="a bundled scene name or a path to a scene folder/yaml")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.add_argument("--resolution", type=number_in(0.01, 5.0, unit=" of metres"), default=0.2,
                      help="ground-truth voxel size, metres")
    info.add_argument("--no-oracle", action="store_true",
                      help="skip the oracle's tour (seconds for a bundled scene, a minute or two for a large mine)")
    info.set_defaults(handler=cmd_info)

    preview = sub.add_parser("preview", help="write a top-view PNG of a scene")
    preview.add_argument("scene", metavar="SCENE")
    preview.add_argument("-o", "--output", required=True, metavar="FILE.png", type=output_file)
    preview.set_defaults(handler=cmd_preview)

    mesh = sub.add_parser("mesh", help="write the wall mesh as built (procedural scenes too)")
    mesh.add_argument("scene", metavar="SCENE")
    mesh.add_argument("-o", "--output", required=True, metavar="FILE.ply", type=output_file,
                      help=".ply, .obj, .stl or .glb")
    mesh.set_defaults(handler=cmd_mesh)

    gen = sub.add_parser("generate", help="write a new random mine scene folder")
    gen.add_argument("--seed", type=int_in(0, 2**32 - 1), required=True)
    gen.add_argument("--size", choices=list(SIZES), default="medium")
    gen.add_argument("--name", default=None, help="scene name (default generated-SIZE-SEED)")
    gen.add_argument("-o", "--output", required=True, metavar="DIR", type=output_folder)
    gen.set_defaults(handler=cmd_generate)

    imp = sub.add_parser("import", help="turn a wall mesh (PLY, OBJ, STL, GLB, DAE) into a scene folder")
    imp.add_argument("mesh", metavar="MESH", help="the wall mesh file")
    imp.add_argument("--start", default=None, metavar="X,Y,Z",
                     help="home, metres in the scene frame (default: the roomiest point inside the mesh)")
    imp.add_argument("--up", choices=("z", "y", "x"), default=None,
                     help="the mesh's up axis (default: as the file says; glTF y, COLLADA its <up_axis>, else z)")
    imp.add_argument("--units", default=None, metavar="UNIT", help="m, cm, mm, ft, in or metres per unit "
                     "(default: as the file says, COLLADA its <unit>, else metres)")
    imp.add_argument("--name", default=None, help="scene name (default: from the file name)")
    imp.add_argument("-o", "--output", required=True, metavar="DIR")
    imp.set_defaults(handler=cmd_import)


def _help(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def cmd_scenes(args: argparse.Namespace) -> int:
    listing = []
    for name in list_scenes():
        try:
            data = yaml.safe_load(resolve_scene_path(name).read_text(encoding="utf-8")) or {}
            description = data.get("description", "") if isinstance(data, dict) else ""
        except (OSError, ValueError, yaml.YAMLError):
            description = "(unreadable scene.yaml)"
        listing.append({"name": name, "description": str(description or ""),
                        "path": str(resolve_scene_path(name).parent)})
    if args.json:
        print(dumps(listing, indent=2))
        return 0
    for item in listing:
        print(f"{item['name']:<16} {item['description']}")
    from explorer.scene.corpus import is_built, load_catalogue, load_splits

    entries = load_catalogue()
    if entries:
        splits = load_splits()
        split_of = {n: split for split, names in splits.items() for n in names}
        print("\ncorpus (use as corpus:NAME; `python scripts/fetch_corpus.py` fetches the mesh scenes):")
        for name, entry in entries.items():
            status = "" if is_built(entry) else " [not fetched]"
            print(f"corpus:{name:<24} {split_of.get(name, '-'):<7} {entry.description}{status}")
    return 0


def scene_info(scene: Scene, resolution_m: float = 0.2, oracle: bool = True) -> dict:
    """The facts `explorer scene info` prints, JSON-ready (lists and floats). The oracle's fields
    (`oracle_tour_m`, `oracle_time_s`, ...) are None when `oracle` is False or the scene has no tour."""
    from explorer.sim.ground_truth import compute_ground_truth

    gt = compute_ground_truth(scene, resolution_m)
    info = {
        "name": scene.name,
        "description": scene.description,
        "source": str(scene.source) if scene.source else None,
        "procedural": scene.network is not None,
        "bounds_min": scene.bounds_min.tolist(),
        "bounds_max": scene.bounds_max.tolist(),
        "start": scene.start.tolist(),
        "hazards": [{"name": h.name, "box": {"min": h.box.min.tolist(), "max": h.box.max.tolist()},
                     "gas": h.gas, "vision": h.vision} for h in scene.hazards],
        "robot": {"radius_m": scene.robot.radius_m, "max_speed_mps": scene.robot.max_speed_mps,
                  "endurance_s": scene.robot.endurance_s},
        "presets": {name: {"budget_s": p.budget_s} for name, p in scene.missions.items()},
        "mesh_vertices": int(len(scene.vertices)),
        "mesh_triangles": int(len(scene.faces)),
        "ground_truth_resolution_m": resolution_m,
        "reachable_free_volume_m3": round(gt.reachable_free_volume_m3, 2),
        "feasible_free_volume_m3": round(gt.feasible_free_volume_m3, 2),
        "interior_volume_m3": round(gt.interior_volume_m3, 2),
    }
    info.update(_oracle_info(scene, gt) if oracle else dict.fromkeys(_ORACLE_FIELDS))
    return info


_ORACLE_FIELDS = ("oracle_tour_m", "oracle_time_s", "oracle_viewpoints", "oracle_coverage",
                  "oracle_coverage_goal", "oracle_compute_s")


def _oracle_info(scene: Scene, truth) -> dict:
    """The oracle's figures of `scene` (scoring only: what a full-knowledge drone would fly)."""
    from explorer.oracle import compute_oracle

    tour = compute_oracle(scene, truth=truth)
    if tour is None:
        return dict.fromkeys(_ORACLE_FIELDS)
    return {"oracle_tour_m": round(tour.tour_m, 2), "oracle_time_s": round(tour.time_s, 2),
            "oracle_viewpoints": tour.n_viewpoints, "oracle_coverage": round(tour.coverage, 4),
            "oracle_coverage_goal": tour.coverage_goal, "oracle_compute_s": round(tour.compute_time_s, 2)}


def cmd_info(args: argparse.Namespace) -> int:
    from explorer.scene.limits import DEFAULT_LIMITS, truth_voxels

    scene = load_scene(args.scene)
    voxels = truth_voxels(scene.bounds_min, scene.bounds_max, args.resolution)
    if voxels > DEFAULT_LIMITS.max_truth_voxels:
        raise UserError(f"--resolution: {args.resolution:g} m voxels over the bounds of {scene.name} make "
                        f"{voxels:.3g} voxels, more than the limit of {DEFAULT_LIMITS.max_truth_voxels} "
                        "(max_truth_voxels); choose a coarser resolution")
    info = scene_info(scene, args.resolution, oracle=not args.no_oracle)
    if args.json:
        print(dumps(info, indent=2))
        return 0
    print(f"{info['name']}: {info['description']}")
    print(f"  bounds      {_v(info['bounds_min'])} .. {_v(info['bounds_max'])} m")
    print(f"  start       {_v(info['start'])}")
    print(f"  mesh        {info['mesh_triangles']} triangles" + (" (procedural)" if info["procedural"] else ""))
    print(f"  free space  reachable {info['reachable_free_volume_m3']:.1f} m3, feasible "
          f"{info['feasible_free_volume_m3']:.1f} m3 (voxels {args.resolution:g} m)")
    if info["oracle_tour_m"] is not None:
        print(f"  oracle      tour {info['oracle_tour_m']:.1f} m, {info['oracle_time_s']:.1f} s at "
              f"{info['robot']['max_speed_mps']:g} m/s, {info['oracle_viewpoints']} viewpoint(s) besides home, "
              f"coverage {info['oracle_coverage']:.3f} (computed in {info['oracle_compute_s']:.1f} s)")
    elif not args.no_oracle:
        print("  oracle      no tour (no feasible space, or home sees the coverage goal by itself)")
    for h in info["hazards"]:
        kinds = ", ".join(f"{k}={h[k]}" for k in ("gas", "vision") if h[k])
        print(f"  hazard      {h['name']}: {kinds}, box {_v(h['box']['min'])} .. {_v(h['box']['max'])}")
    for name, preset in info["presets"].items():
        budget = preset["budget_s"]
        print(f"  preset      {name}: " + ("unlimited" if budget is None else f"budget {budget:g} s"))
    return 0


def _v(values: list[float]) -> str:
    return "[" + ", ".join(f"{v:g}" for v in np.round(values, 2)) + "]"


def cmd_preview(args: argparse.Namespace) -> int:
    from explorer.scene.preview import render_preview

    scene = load_scene(args.scene)
    try:
        path = render_preview(scene, args.output)
    except OSError as exc:
        raise UserError(f"cannot write {args.output}: {exc}") from None
    print(f"wrote {path}")
    return 0


def cmd_mesh(args: argparse.Namespace) -> int:
    import trimesh

    scene = load_scene(args.scene)
    out = Path(args.output)
    if out.suffix.lower() not in (".ply", ".obj", ".stl", ".glb"):
        raise UserError(f"unsupported mesh format {out.suffix or '(none)'!r}; expected .ply, .obj, .stl or .glb")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        trimesh.Trimesh(scene.vertices, scene.faces, process=False).export(str(out))
    except OSError as exc:
        raise UserError(f"cannot write {out}: {exc}") from None
    print(f"wrote {out} ({len(scene.faces)} triangles)")
    return 0


def _parse_start(text: str | None) -> np.ndarray | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(np.isfinite(values)):
        raise UserError(f"--start: expected X,Y,Z in metres (three numbers), got {text!r}")
    return np.array(values)


def _parse_units(text: str | None) -> str | float | None:
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        return text
    if not value > 0:
        raise UserError(f"--units: expected a positive number of metres per unit or a unit name, got {text!r}")
    return value


def cmd_import(args: argparse.Namespace) -> int:
    from explorer.scene.importer import import_mesh

    if args.name is not None and not NAME_PATTERN.match(args.name):
        raise UserError(f"--name: expected letters, digits, '-' and '_', got {args.name!r}")
    result = import_mesh(args.mesh, args.output, start=_parse_start(args.start), up=args.up,
                         units=_parse_units(args.units), name=args.name)
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    leak = result.leak_message()
    if leak:
        print(f"warning: {leak}", file=sys.stderr)
    where = ", ".join(f"{v:.2f}" for v in result.start)
    room = "" if result.start_clearance_m is None else f" ({result.start_clearance_m:.1f} m from the nearest wall)"
    print(f"wrote {result.scene_yaml}: start [{where}]{room}")
    return 0


def cmd_generate(args: argparse.Namespace) -> int:
    data = generate_scene(args.seed, args.size, name=args.name)
    path = write_scene(data, args.output)
    load_scene(path)  # the generated file must load: fail here rather than later
    print(f"wrote {path}: {data['description']}")
    return 0
