"""The live 3D view (viser), driven by the mission's events.

Layers, each a frame node whose visibility a viser GUI checkbox or the API switches: the mine mesh
(translucent, off by default: the user sees what the drone knows), the fused point cloud coloured by
height, occupied voxels, frontier clusters, regions coloured by state with labels, the semantic graph
(nodes and edges), the planned path, the flown trajectory, the drone with its sensor range, and hazard
boxes once a sensor reported them. Nodes are created once and their handles kept; events only update
the pending data (cheap, in the runner thread) and a flush at most `flush_hz` times a second applies
what changed inside `server.atomic()`. Heavy layers (cloud, voxels) are re-sent at most every 2 s.

`read_only`: viser's websocket takes no token, so a server reachable from other machines offers no
GUI inputs at all (no layer checkboxes, no cut-away slider): whoever connects sees the view and can
change nothing; layers are switched through the token-guarded REST API
(`PUT /api/scene3d/layers/{name}`). `explorer serve` makes the view read-only off loopback.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import viser

from explorer.common.events import Event
from explorer.log import get_logger
from explorer.scene.model import Hazard, Scene

from . import conversions as conv
from .scene3d_data import EventData

log = get_logger(__name__)

LAYERS: tuple[tuple[str, str, str, bool], ...] = (  # (name, node path, label, visible by default)
    ("mesh", "/mesh", "Mine mesh (ground truth)", False),
    ("cloud", "/map/cloud", "Fused point cloud", True),
    ("occupied", "/map/occupied", "Occupied voxels", True),
    ("frontiers", "/map/frontiers", "Frontier clusters", True),
    ("regions", "/regions", "Regions", True),
    ("graph", "/graph", "Semantic graph", True),
    ("plan", "/plan", "Planned path", True),
    ("trajectory", "/trajectory", "Flown trajectory", True),
    ("drone", "/drone", "Drone + sensor range", True),
    ("hazards", "/hazards", "Known hazards", True),
)
OCCUPIED_MAX_POINTS = 150_000
HEAVY_PERIOD_S = 2.0
HAZARD_COLOURS = {"gas": (235, 70, 70), "vision": (200, 170, 90)}
_EMPTY_POINT = np.zeros((1, 3), np.float32)
_EMPTY_SEGMENT = np.zeros((1, 2, 3), np.float32)


class Scene3D:
    """The viser scene of the console. Methods are called from the runner thread (begin, on_event,
    end), from request threads (layers, set_layer_visible) and from viser's GUI callbacks."""

    def __init__(self, server: viser.ViserServer, flush_hz: float = 6.0, read_only: bool = False) -> None:
        self.server = server
        self.read_only = read_only
        self.flush_period_s = 1.0 / flush_hz
        self.flushes = 0
        self._lock = threading.RLock()
        self._visible = {name: default for name, _, _, default in LAYERS}
        self._roots: dict[str, Any] = {}
        self._handles: dict[str, Any] = {}
        self._region_nodes: dict[str, tuple[Any, Any]] = {}
        self._region_looks: dict[str, tuple] = {}
        self._occupied_sent: tuple | None = None
        self._hazard_nodes: dict[str, Any] = {}
        self._scene: Scene | None = None
        self._pending = EventData()
        self._last_flush = 0.0
        self._last_heavy = 0.0
        self._checkboxes: dict[str, Any] = {}
        server.scene.set_up_direction("+z")
        server.gui.configure_theme(dark_mode=True, control_width="small", show_logo=False,
                                   show_share_button=False, brand_color=(255, 176, 32))
        server.gui.main_panel.float(width=230)
        server.gui.main_panel.minimize()  # folded: the drone's view first, the panel opens on a click
        self.follow = False  # the camera follows the drone (every client's, keeping its offset)
        self._build_gui()

    # -- layers ---------------------------------------------------------------------------------------

    def _build_gui(self) -> None:
        self._layer_list: Any = None
        # folded by default: the view is the drone's, the panel opens on a click
        with self.server.gui.add_folder("Layers", expand_by_default=False):
            if self.read_only:
                self._layer_list = self.server.gui.add_markdown(self._layer_text())
            else:
                for name, _, label, default in LAYERS:
                    box = self.server.gui.add_checkbox(label, initial_value=default)
                    box.on_update(self._checkbox_callback(name))
                    self._checkboxes[name] = box
        self._follow_box: Any = None
        if not self.read_only:
            self._follow_box = self.server.gui.add_checkbox("Follow the drone", initial_value=False)
            self._follow_box.on_update(lambda ev: self.set_follow(bool(ev.target.value)))
        self._status = self.server.gui.add_markdown("*No mission yet.*")
        self._cut_slider: Any = None
        self._cut_z: float | None = None
        self._z_range: tuple[float, float] = (0.0, 1.0)
        self._recut = False
        self._mission: Any = None
        self._replaying: str | None = None  # the mission a replay shows, None while a live one does
        self._replay_points: np.ndarray | None = None

    def _layer_text(self) -> str:
        """The read-only view's list of layers (switched in the console, with the token)."""
        lines = [f"- {label}: {'shown' if self._visible[name] else 'hidden'}" for name, _, label, _ in LAYERS]
        return "\n".join(["*Read-only view: layers are switched through the console.*", *lines])

    def _make_cut_slider(self, scene: Scene) -> None:
        """A cut-away height: map points above it are hidden so the tunnels can be seen from above."""
        lo, hi = float(scene.bounds_min[2]), float(scene.bounds_max[2])
        self._z_range = (lo, hi)
        self._cut_z = min(hi, float(scene.start[2]) + 0.7)
        if self.read_only:
            return
        if self._cut_slider is not None:  # one slider for every mission: a removed one stays in viser's buffer
            self._cut_slider.min, self._cut_slider.max = round(lo, 1), round(hi, 1) + 0.1
            self._cut_slider.value = round(self._cut_z, 1)
            return
        self._cut_slider = self.server.gui.add_slider("Ceiling cut (z, m)", min=round(lo, 1), max=round(hi, 1) + 0.1,
                                                      step=0.1, initial_value=round(self._cut_z, 1),
                                                      hint="hide map points above this height")
        self._cut_slider.on_update(lambda ev: self._set_cut(float(ev.target.value)))

    def _set_cut(self, z: float) -> None:
        with self._lock:
            self._cut_z = z
            self._recut = True
            if self._mission is not None:
                self.flush(self._mission)
            elif self._replay_points is not None:
                cloud = self._cut(self._replay_points)
                self._set_points("cloud", cloud, conv.colours_by_height(cloud, *self._z_range))

    def _cut(self, points: np.ndarray) -> np.ndarray:
        if self._cut_z is None or len(points) == 0:
            return points
        return points[points[:, 2] <= self._cut_z]

    def _checkbox_callback(self, name: str) -> Any:
        def on_update(event: Any) -> None:
            self.set_layer_visible(name, bool(event.target.value))

        return on_update

    def layers(self) -> list[dict[str, Any]]:
        return [{"name": n, "label": label, "visible": self._visible[n]} for n, _, label, _ in LAYERS]

    def set_layer_visible(self, name: str, visible: bool) -> dict[str, Any]:
        with self._lock:
            self._visible[name] = visible
            root = self._roots.get(name)
            if root is not None:
                root.visible = visible
            box = self._checkboxes.get(name)
            if box is not None and box.value != visible:
                box.value = visible
            if self._layer_list is not None:
                self._layer_list.content = self._layer_text()
        return next(layer for layer in self.layers() if layer["name"] == name)

    # -- the camera -----------------------------------------------------------------------------------

    def set_follow(self, follow: bool) -> bool:
        """Follow the drone with every client's camera: it looks at the drone and moves with it, keeping
        the offset the user chose (orbit and zoom still work); off, the camera stays where it is."""
        with self._lock:
            self.follow = bool(follow)
            if self._follow_box is not None and self._follow_box.value != self.follow:
                self._follow_box.value = self.follow
            if self.follow:
                self._move_cameras(self._handles["drone"].position if "drone" in self._handles else None)
        return self.follow

    def _move_cameras(self, drone: Any) -> None:
        """Point every client's camera at the drone, moving it by as much as the look-at point moves
        (so the user's orbit and zoom stay). A client whose camera has not reported yet is skipped
        until it has."""
        if not self.follow or drone is None:
            return
        where = np.asarray(drone, float).reshape(3)
        for client in self.server.get_clients().values():
            camera = client.camera
            try:
                look = np.asarray(camera.look_at, float)
                position = np.asarray(camera.position, float)
            except AssertionError:  # viser: no camera state from this client yet
                continue
            shift = where - look
            if not np.any(np.abs(shift) > 1e-6):
                continue
            with client.atomic():
                camera.position = _tuple(position + shift)
                camera.look_at = _tuple(where)

    # -- the scene ------------------------------------------------------------------------------------

    def begin(self, scene: Scene) -> None:
        """A new mission (or the scene shown at start): clear everything and draw the static parts."""
        with self._lock:
            self._scene = scene
            self._mission = None
            self._replaying = None
            self._replay_points = None
            self._make_cut_slider(scene)
            self._pending = EventData(position=np.asarray(scene.start, np.float32))
            for box, label in self._region_nodes.values():
                box.remove()
                label.remove()
            for node in self._hazard_nodes.values():
                node.remove()
            self._region_nodes.clear()
            self._region_looks.clear()
            self._occupied_sent = None
            self._hazard_nodes.clear()
            self.server.scene.reset()
            self._create_nodes(scene)
            self._status.content = f"**{scene.name}**: ready"
            self._last_flush = self._last_heavy = 0.0

    def _create_nodes(self, scene: Scene) -> None:
        sc = self.server.scene
        for name, path, _, _ in LAYERS:
            self._roots[name] = sc.add_frame(path, show_axes=False, visible=self._visible[name])
        h = self._handles
        h["mesh"] = sc.add_mesh_simple("/mesh/walls", scene.vertices.astype(np.float32),
                                       scene.faces.astype(np.uint32), color=(150, 150, 160), opacity=0.18,
                                       side="double", cast_shadow=False, receive_shadow=False)
        h["cloud"] = sc.add_point_cloud("/map/cloud/points", _EMPTY_POINT, (0, 0, 0), point_size=0.06,
                                        precision="float32", visible=False)
        h["occupied"] = sc.add_point_cloud("/map/occupied/voxels", _EMPTY_POINT, (0, 0, 0), point_size=0.2,
                                           point_shape="square", precision="float32", visible=False)
        h["frontiers"] = sc.add_point_cloud("/map/frontiers/centroids", _EMPTY_POINT, (230, 60, 230),
                                            point_size=0.5, point_shape="circle", precision="float32",
                                            visible=False)
        h["graph_nodes"] = sc.add_point_cloud("/graph/nodes", _EMPTY_POINT, (255, 255, 255), point_size=0.7,
                                              point_shape="circle", precision="float32", visible=False)
        h["graph_edges"] = sc.add_line_segments("/graph/edges", _EMPTY_SEGMENT, (230, 230, 230),
                                                thickness=3.0, thickness_units="screen", visible=False)
        h["plan"] = sc.add_line_segments("/plan/path", _EMPTY_SEGMENT, (255, 150, 30), thickness=4.0,
                                         thickness_units="screen", visible=False)
        h["trajectory"] = sc.add_line_segments("/trajectory/line", _EMPTY_SEGMENT, (60, 220, 255),
                                               thickness=3.0, thickness_units="screen", visible=False)
        start = _tuple(scene.start)
        h["drone"] = sc.add_icosphere("/drone/body", radius=max(scene.robot.radius_m, 0.15),
                                      color=(255, 90, 40), position=start)
        h["range"] = sc.add_icosphere("/drone/range", radius=scene.sensor.range_m, color=(255, 140, 60),
                                      wireframe=True, opacity=0.06, subdivisions=2, position=start)
        sc.add_icosphere("/home", radius=0.25, color=(80, 255, 120), position=start)
        sc.add_label("/home/label", "home", position=start, anchor="bottom-center", font_screen_scale=0.8)
        centre = (np.asarray(scene.bounds_min) + np.asarray(scene.bounds_max)) / 2
        size = np.asarray(scene.bounds_max) - np.asarray(scene.bounds_min)
        sc.add_grid("/ground", width=float(size[0]), height=float(size[1]), cell_size=1.0, section_size=5.0,
                    position=(float(centre[0]), float(centre[1]), float(scene.bounds_min[2])),
                    cell_color=(60, 60, 70), section_color=(90, 90, 110))
        cam = self.server.initial_camera
        cam.look_at = _tuple(centre)
        reach = float(max(size[:2]))
        cam.position = (float(centre[0]), float(centre[1]) - 0.55 * reach, float(centre[2]) + 0.6 * reach)
        cam.up = (0.0, 0.0, 1.0)

    # -- events (runner thread) -----------------------------------------------------------------------

    def on_event(self, event: Event, mission: Any) -> None:
        shown = set(self._hazard_nodes)
        self._pending.take(event, self._scene, shown)
        now = time.monotonic()
        if event.kind == "end" or now - self._last_flush >= self.flush_period_s:
            self.flush(mission, force_heavy=event.kind == "end")

    def end(self, mission: Any) -> None:
        self.flush(mission, force_heavy=True)

    # -- flush ----------------------------------------------------------------------------------------

    def flush(self, mission: Any, force_heavy: bool = False) -> None:
        """Apply what changed since the last flush, in one atomic batch."""
        now = time.monotonic()
        heavy = force_heavy or now - self._last_heavy >= HEAVY_PERIOD_S
        with self._lock:
            self._last_flush = now
            p = self._pending
            self._mission = mission
            cloud = self._pending.merge_cloud() if heavy or self._recut else None
            if cloud is None and self._recut:
                cloud = self._pending.cloud
            occupied = self._occupied(mission) if heavy or self._recut else None
            self._recut = False
            view = conv.graph_view(mission.graph, None, 0.0) if "graph" in p.dirty else None
            regions = dict(p.region_boxes) if view is not None else {}
            with self.server.atomic():
                if cloud is not None:
                    cloud = self._cut(cloud)
                    self._set_points("cloud", cloud, conv.colours_by_height(cloud, *self._z_range))
                if occupied is not None:
                    occupied = self._cut(occupied)
                    shade = conv.colours_by_height(occupied, *self._z_range) * 0.45 + 70
                    self._set_points("occupied", occupied, shade.astype(np.uint8))
                self._apply_light(p)
                if view is not None:
                    self._apply_graph(view, regions)
            p.dirty.clear()
            if heavy:
                self._last_heavy = now
            self.flushes += 1
            self._update_status(mission)

    # -- replay (request threads) ----------------------------------------------------------------------

    def show_frame(self, mission_id: str, scene: Scene, frame: Any, graph: dict[str, Any]) -> None:
        """Show a recorded mission at a moment (explorer.recording.Frame): the map then (its recorded
        points, one per map cell, as the cloud and the occupied layer), the drone, the paths flown and
        planned, the frontiers, the regions and the graph. The scene is drawn afresh when the view held
        another mission or scene; after that a frame only updates the nodes."""
        with self._lock:
            if self._replaying != mission_id or self._scene is None or self._scene.name != scene.name:
                self.begin(scene)
                self._replaying = mission_id
            self._mission = None
            points = np.asarray(frame.points, np.float32).reshape(-1, 3)
            cloud = self._cut(points)
            p = EventData(position=None if frame.position is None else np.asarray(frame.position, np.float32),
                          trajectory=[np.asarray(q, np.float32) for q in frame.trajectory], plan=frame.plan,
                          frontiers=frame.frontiers)
            p.dirty.update(("drone", "trajectory", "plan", "frontiers"))
            with self.server.atomic():
                self._set_points("cloud", cloud, conv.colours_by_height(cloud, *self._z_range))
                self._handles["occupied"].visible = False  # the recorded points are the map at its resolution
                if len(p.trajectory) < 2:
                    self._handles["trajectory"].visible = False
                if p.plan is None or len(p.plan) < 2:
                    self._handles["plan"].visible = False
                    p.plan = None
                self._apply_light(p)
                self._apply_graph(graph, frame.region_boxes)
            self._replay_points = points
            status = frame.status or {}
            cov = status.get("coverage")
            self._status.content = (f"**replay {mission_id}** · t = {frame.time_s:.0f} s · "
                                    f"coverage {'–' if cov is None else f'{100 * cov:.0f} %'} · "
                                    f"region {status.get('current_region') or '–'}")

    def _apply_light(self, p: EventData) -> None:
        h = self._handles
        if "drone" in p.dirty and p.position is not None:
            pos = tuple(float(v) for v in p.position)
            h["drone"].position = pos
            h["range"].position = pos
            self._move_cameras(pos)
        if "trajectory" in p.dirty and len(p.trajectory) >= 2:
            self._set_segments("trajectory", conv.polyline_segments(np.asarray(p.trajectory)), (60, 220, 255))
        if "plan" in p.dirty and p.plan is not None:
            self._set_segments("plan", conv.polyline_segments(p.plan), (255, 150, 30))
        if "frontiers" in p.dirty and p.frontiers is not None:
            self._set_points("frontiers", p.frontiers, np.tile(np.array([[230, 60, 230]], np.uint8),
                                                               (len(p.frontiers), 1)))
        for hz in p.hazards_seen:
            self._add_hazard(hz)
        p.hazards_seen.clear()

    def _set_points(self, key: str, points: np.ndarray, colours: np.ndarray) -> None:
        handle = self._handles[key]
        if len(points) == 0:
            handle.visible = False
            return
        handle.points = points.astype(np.float32)
        handle.colors = colours.astype(np.uint8)
        handle.visible = True

    def _set_segments(self, key: str, segments: np.ndarray, colour: tuple[int, int, int]) -> None:
        handle = self._handles[key]
        if len(segments) == 0:
            handle.visible = False
            return
        handle.points = segments.astype(np.float32)
        handle.colors = np.broadcast_to(np.asarray(colour, np.uint8), segments.shape).copy()
        handle.visible = True

    def _occupied(self, mission: Any) -> np.ndarray | None:
        try:
            points = np.asarray(mission.map.occupied_points(), np.float32)
        except Exception:
            return None
        if len(points) > OCCUPIED_MAX_POINTS:
            points = points[:: int(np.ceil(len(points) / OCCUPIED_MAX_POINTS))]
        signature = (len(points), float(points.sum()) if len(points) else 0.0, self._cut_z)
        if signature == self._occupied_sent:
            return None  # the map's occupied voxels did not change: send nothing
        self._occupied_sent = signature
        self._handles["occupied"].point_size = float(getattr(mission.map, "resolution_m", 0.2))
        return points

    def _apply_graph(self, view: dict[str, Any], boxes: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
        nodes = view["nodes"]
        if nodes:
            where = np.asarray([n["position"] for n in nodes], np.float32)
            colours = np.asarray([conv.REGION_COLOURS[n["state"]] for n in nodes], np.uint8)
            self._set_points("graph_nodes", where, colours)
        self._set_segments("graph_edges", conv.edge_segments(view), (220, 220, 230))
        seen = set()
        for n in nodes:
            seen.add(n["id"])
            self._update_region(n, boxes.get(n["id"]))
        for rid in list(self._region_nodes):
            if rid not in seen:
                box, label = self._region_nodes.pop(rid)
                self._region_looks.pop(rid, None)
                box.remove()
                label.remove()

    def _update_region(self, node: dict[str, Any], bbox: tuple[np.ndarray, np.ndarray] | None) -> None:
        colour = conv.REGION_COLOURS[node["state"]]
        centre = np.asarray(node["position"], float)
        dims = np.array([1.0, 1.0, 1.0])
        if bbox is not None:
            centre, dims = (bbox[0] + bbox[1]) / 2, np.maximum(bbox[1] - bbox[0], 0.2)
        rid = node["id"]
        text = node["label"]
        look = (colour, _tuple(dims), _tuple(centre), text, _tuple(node["position"]))
        if self._region_looks.get(rid) == look:
            return  # unchanged: send nothing
        self._region_looks[rid] = look
        if rid not in self._region_nodes:
            sc = self.server.scene
            box = sc.add_box(f"/regions/{rid}/box", color=colour, dimensions=_tuple(dims), wireframe=True,
                             position=_tuple(centre))
            label = sc.add_label(f"/regions/{rid}/label", text, position=_tuple(node["position"]),
                                 anchor="bottom-center", font_screen_scale=0.65)
            self._region_nodes[rid] = (box, label)
            return
        box, label = self._region_nodes[rid]
        box.color, box.dimensions, box.position = colour, _tuple(dims), _tuple(centre)
        label.text, label.position = text, _tuple(node["position"])

    def _add_hazard(self, hz: Hazard) -> None:
        kind = "gas" if hz.gas == "flammable" else "vision"
        centre = _tuple((hz.box.min + hz.box.max) / 2)
        sc = self.server.scene
        box = sc.add_box(f"/hazards/{hz.name}", color=HAZARD_COLOURS[kind], dimensions=_tuple(hz.box.size),
                         opacity=0.25, position=centre, cast_shadow=False, receive_shadow=False)
        sc.add_label(f"/hazards/{hz.name}/label", f"{hz.name}: {hz.gas or hz.vision}", position=centre,
                     anchor="center-center")
        self._hazard_nodes[hz.name] = box

    def _update_status(self, mission: Any) -> None:
        state = getattr(mission, "state", None)
        if state is None:
            return
        s = conv.state_to_status(state)
        cov = "–" if s["coverage"] is None else f"{100 * s['coverage']:.0f} %"
        bat = "–" if s["battery_remaining_s"] is None else f"{s['battery_remaining_s']:.0f} s"
        self._status.content = (f"**{s['phase'] or 'mission'}** · t = {s['time_s']:.0f} s · battery {bat} · "
                                f"coverage {cov} · region {s['current_region'] or '–'}")


def _tuple(values: Any) -> tuple[float, float, float]:
    """viser wants plain floats (msgpack cannot pack numpy scalars)."""
    x, y, z = (float(v) for v in np.asarray(values, float).reshape(3))
    return (x, y, z)
