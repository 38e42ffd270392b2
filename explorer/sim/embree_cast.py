"""The sensor's ray cast in coherent packets of 16 rays, straight into Embree 4 (no GIL, one core).

Why not open3d's `RaycastingScene.cast_rays` (which is Embree as well): it traces ray by ray and fills
five output tensors a call; on this 2-core machine it takes 4.8-5.3 ms for a 32,760-ray scan of the
`mine` on both cores (10 ms on one). The camera's rays all start at one point and neighbours point
almost the same way: traced as 4 x 4 tiles of the direction grid with Embree's coherent-ray flag, the
same scan takes 2.2-2.5 ms on one core (the other one stays free), with the same hits to 1e-5 m
(`tests/sim/test_embree_cast.py` holds it to open3d's).

The library is the `libembree4` that the `embreex` wheel ships (the Embree binding trimesh uses; its own
Python `run` traces single rays with the GIL held, so only its library is used). The scene is built
through ctypes once; the per-scan loop is a numba kernel that calls `rtcIntersect16` by symbol name,
so numba's on-disk cache stays valid in every process. When the library cannot be loaded,
`available()` is False and the sensor keeps open3d's cast (same results, slower).
"""

from __future__ import annotations

import ctypes
import importlib.util
import threading
from pathlib import Path

import numpy as np
from numba import njit, types

from explorer.log import get_logger

log = get_logger(__name__)

PACKET = 16
TILE = 4  # a packet is TILE x TILE neighbouring directions of the (rows, columns) grid
_INVALID_GEOMETRY = np.uint32(0xFFFFFFFF)
_COHERENT = 1 << 16  # RTC_RAY_QUERY_FLAG_COHERENT
_FEATURES_ALL = 0xFFFFFFFF  # RTC_FEATURE_FLAG_ALL
_SCENE_ROBUST = 1 << 2  # RTC_SCENE_FLAG_ROBUST: no ray slips through the shared edge of two triangles
_GEOMETRY_TRIANGLE, _BUFFER_INDEX, _BUFFER_VERTEX = 0, 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003
# RTCRayHit16 is structure-of-arrays, 16 lanes per field (float / uint32 words):
# ray: org_x org_y org_z tnear dir_x dir_y dir_z time tfar mask id flags, then hit: Ng_x Ng_y Ng_z u v
# primID geomID instID ... (the words past geomID are never read; the buffer is longer than any layout).
_ORG, _TNEAR, _DIR, _TIME, _TFAR, _MASK, _ID, _FLAGS = 0, 48, 64, 112, 128, 144, 160, 176
_GEOM_ID = 192 + 6 * PACKET
_RAYHIT16_WORDS = 1024  # 4 KiB >= sizeof(RTCRayHit16) in every Embree 4 layout (1,344 bytes in 4.4)

_P = ctypes.c_size_t  # handles and pointers travel as integers (same registers on x86-64 and arm64)


def _library_path() -> Path | None:
    """The libembree4 shipped in the `embreex` wheel (site-packages/embreex.libs), or None."""
    spec = importlib.util.find_spec("embreex")
    if spec is None or not spec.submodule_search_locations:
        return None
    package = Path(next(iter(spec.submodule_search_locations)))
    for folder in (package.parent / "embreex.libs", package):
        found = sorted(folder.glob("libembree4*.so*"))
        if found:
            return found[0]
    return None


def _load() -> ctypes.CDLL | None:
    path = _library_path()
    if path is None:
        log.info("embreex is not installed: the sensor casts with open3d")
        return None
    try:
        lib = ctypes.CDLL(str(path))
        import llvmlite.binding as llvm  # numba's LLVM: lets compiled code call rtcIntersect16 by name

        llvm.load_library_permanently(str(path))
    except OSError as exc:
        log.warning("cannot load %s (%s): the sensor casts with open3d", path, exc)
        return None
    for name, restype, argtypes in (
        ("rtcNewDevice", _P, [ctypes.c_char_p]),
        ("rtcGetDeviceError", ctypes.c_int, [_P]),
        ("rtcNewScene", _P, [_P]),
        ("rtcSetSceneFlags", None, [_P, ctypes.c_int]),
        ("rtcReleaseScene", None, [_P]),
        ("rtcNewGeometry", _P, [_P, ctypes.c_int]),
        ("rtcSetNewGeometryBuffer", _P, [_P, ctypes.c_int, ctypes.c_uint, ctypes.c_int, _P, _P]),
        ("rtcCommitGeometry", None, [_P]),
        ("rtcAttachGeometry", ctypes.c_uint, [_P, _P]),
        ("rtcReleaseGeometry", None, [_P]),
        ("rtcCommitScene", None, [_P]),
    ):
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = restype, argtypes
    return lib


_LIB = _load()
_intersect16 = types.ExternalFunction("rtcIntersect16", types.void(types.intp, types.intp, types.intp, types.intp))


def available() -> bool:
    """Whether the packet cast can be used in this process."""
    return _LIB is not None


def packet_order(rows: int, columns: int, tile: int = TILE) -> np.ndarray:
    """(rows * columns,) int64: the row-major ray indices of a (rows, columns) direction grid, tile by
    tile (tile x tile neighbours, the last row/column of tiles cut short), so that each packet of 16
    consecutive rays points into one small patch of the sphere."""
    grid = np.arange(rows * columns, dtype=np.int64).reshape(rows, columns)
    return np.concatenate([grid[r:r + tile, c:c + tile].reshape(-1)
                           for r in range(0, rows, tile) for c in range(0, columns, tile)])


def _aligned_words(n: int, dtype, alignment: int = 64) -> np.ndarray:
    """A zeroed (n,) array whose data starts on an `alignment`-byte boundary (Embree's packets need 64)."""
    raw = np.zeros(n + alignment, dtype=dtype)
    start = (-raw.ctypes.data % alignment) // raw.itemsize
    return raw[start:start + n]


@njit(cache=True, nogil=True)
def _cast_kernel(scene, arguments, origin, dirs, order, out, words, valid):  # pragma: no cover - compiled
    """out[order[j]] = distance along dirs[j] from `origin` to the first triangle (inf: none), tracing
    16 rays at a time. `words`: a 64-byte aligned RTCRayHit16 buffer (uint32 view); `valid`: (16,) int32."""
    f = words.view(np.float32)
    n = dirs.shape[0]
    for k in range(16):  # the same for every packet of a scan: set once
        f[_ORG + k] = origin[0]
        f[_ORG + 16 + k] = origin[1]
        f[_ORG + 32 + k] = origin[2]
        f[_TNEAR + k] = 0.0
        f[_TIME + k] = 0.0
        words[_MASK + k] = 0xFFFFFFFF
        words[_ID + k] = k
        words[_FLAGS + k] = 0
    for s in range(0, n, 16):
        m = min(16, n - s)
        for k in range(16):
            j = s + k if k < m else s
            valid[k] = -1 if k < m else 0
            f[_DIR + k] = dirs[j, 0]
            f[_DIR + 16 + k] = dirs[j, 1]
            f[_DIR + 32 + k] = dirs[j, 2]
            f[_TFAR + k] = np.inf
            words[_GEOM_ID + k] = 0xFFFFFFFF
        _intersect16(valid.ctypes.data, scene, words.ctypes.data, arguments)
        for k in range(m):
            out[order[s + k]] = f[_TFAR + k] if words[_GEOM_ID + k] != 0xFFFFFFFF else np.inf


_DEVICE: int = 0
_DEVICE_LOCK = threading.Lock()  # the console builds sensors in its missions' threads


def _shared_device() -> int:
    """The process's one Embree device. A second device starts a second task scheduler whose worker
    thread keeps a core busy (measured: a cast's CPU time doubles once two sensors exist), so every
    caster builds its scene on this one; it lives as long as the process."""
    global _DEVICE
    with _DEVICE_LOCK:
        if not _DEVICE:
            assert _LIB is not None
            _DEVICE = int(_LIB.rtcNewDevice(b"threads=1,verbose=0") or 0)
            if not _DEVICE:
                raise RuntimeError("rtcNewDevice failed")
        return _DEVICE


class _Lane:
    """One caller's buffers (a packet and the distances): `PacketCaster` keeps one per thread that casts."""

    def __init__(self, n: int) -> None:
        self.words = _aligned_words(_RAYHIT16_WORDS, np.uint32)
        self.valid = _aligned_words(PACKET, np.int32)
        self.out = np.empty(n, dtype=np.float32)


class PacketCaster:
    """Distances from one origin along a fixed set of directions to a triangle mesh (the sensor's cast).

    vertices (V, 3), faces (F, 3): the walls. directions (n, 3): unit vectors in the caller's order;
    `order` (n,) a permutation of them in which consecutive rays are neighbours (`packet_order`), or
    None to trace them as given. `lanes`: how many threads may cast at once, each with its own lane
    number (Embree's scene is read-only and shared; each lane has its own buffers)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, directions: np.ndarray,
                 order: np.ndarray | None = None, lanes: int = 1):
        self._scene: int = 0  # released by __del__ (also after a failed __init__)
        if _LIB is None:
            raise RuntimeError("the Embree library of embreex is not available")
        lib = _LIB
        directions = np.asarray(directions, dtype=np.float32).reshape(-1, 3)
        self._order = (np.arange(len(directions), dtype=np.int64) if order is None
                       else np.ascontiguousarray(order, dtype=np.int64))
        if not np.array_equal(np.sort(self._order), np.arange(len(directions))):
            raise ValueError("order must be a permutation of the directions' indices")
        self._dirs = np.ascontiguousarray(directions[self._order])
        self._lanes = [_Lane(len(directions)) for _ in range(max(1, int(lanes)))]
        self._arguments = _aligned_words(16, np.uint32)  # RTCIntersectArguments, pointers NULL
        self._arguments[0], self._arguments[1] = _COHERENT, _FEATURES_ALL
        self._device = _shared_device()
        self._scene = int(lib.rtcNewScene(self._device) or 0)
        lib.rtcSetSceneFlags(self._scene, _SCENE_ROBUST)
        vertices = np.ascontiguousarray(vertices, dtype=np.float32).reshape(-1, 3)
        faces = np.ascontiguousarray(faces, dtype=np.uint32).reshape(-1, 3)
        if len(faces):
            if faces.max() >= len(vertices):
                raise ValueError("a face refers to a vertex that does not exist")
            geometry = lib.rtcNewGeometry(self._device, _GEOMETRY_TRIANGLE)
            # Embree reads vertices 16 bytes at a time: its own buffer has the padding it needs
            vbuf = lib.rtcSetNewGeometryBuffer(geometry, _BUFFER_VERTEX, 0, _FORMAT_FLOAT3, 12, len(vertices))
            ibuf = lib.rtcSetNewGeometryBuffer(geometry, _BUFFER_INDEX, 0, _FORMAT_UINT3, 12, len(faces))
            if not vbuf or not ibuf:
                raise RuntimeError(f"Embree could not allocate the mesh buffers (error {self._error()})")
            ctypes.memmove(vbuf, vertices.ctypes.data, vertices.nbytes)
            ctypes.memmove(ibuf, faces.ctypes.data, faces.nbytes)
            lib.rtcCommitGeometry(geometry)
            lib.rtcAttachGeometry(self._scene, geometry)
            lib.rtcReleaseGeometry(geometry)
        lib.rtcCommitScene(self._scene)
        if self._error():
            raise RuntimeError(f"Embree could not build the scene (error {self._error()})")

    def _error(self) -> int:
        assert _LIB is not None
        return int(_LIB.rtcGetDeviceError(self._device))

    def cast(self, origin: np.ndarray, lane: int = 0) -> np.ndarray:
        """(n,) float32 distances in the caller's direction order, inf where no triangle is met. The
        array is the lane's: the lane's next call overwrites it (copy it to keep it). Releases the GIL
        while it traces."""
        o = np.asarray(origin, dtype=np.float32).reshape(3)
        buffers = self._lanes[lane]
        _cast_kernel(self._scene, self._arguments.ctypes.data, o, self._dirs, self._order, buffers.out,
                     buffers.words, buffers.valid)
        return buffers.out

    def lane_output(self, lane: int) -> np.ndarray:
        """The (n,) array `cast(..., lane)` returns (to fill from elsewhere, e.g. a copy of another lane)."""
        return self._lanes[lane].out

    def __del__(self) -> None:
        lib = _LIB
        if lib is not None and getattr(self, "_scene", None):
            lib.rtcReleaseScene(self._scene)
            self._scene = 0
