"""Read spherical light field (.slf) files from Python, numpy in and out.

A thin layer over the slf C API (reader/include/slf.h, spec/slf.md) through ctypes::

    import numpy as np, slf
    with slf.open("bunny.slf") as field:
        print(field.description.directional_level, field.file_header.file_size)
        colours = field.lookup(np.arange(field.vertex_count), [0.0, 0.0, -1.0])  # (V, 4) uint8
        image = field.sphere(0)                                                 # (h, w, C) uint8

Every failure raises :class:`slf.Error`, which carries the C API's code (:class:`ErrorCode`)
and message. Directions and points are in the model frame (spec/slf.md 5.2); a direction
points along the viewing ray. Array arguments broadcast against each other like numpy's
(``lookup(vertices, one_direction)``), and results have the broadcast shape plus a last axis
of 4 (RGBA; alpha is 255 for RGB fields).
"""

import ctypes
import dataclasses
import enum
import json
import os
import threading
from typing import Dict, Iterator, List, Optional, Tuple

import numpy as np

from . import _capi

__all__ = ["Error", "ErrorCode", "Field", "FieldDescription", "FileHeader", "FileInfo", "ProxyHits", "Issue", "open", "validate"]
__version__ = "1.0.0"


class ErrorCode(enum.IntEnum):
    """The C API's slf_error values (stable; equal to slf::ErrorCode)."""
    OK = 0
    INVALID_ARGUMENT = 1
    IO = 2
    FORMAT = 3
    UNSUPPORTED = 4
    LIMIT_EXCEEDED = 5
    OUT_OF_RANGE = 6
    CHECKSUM = 7
    TRUNCATED = 8
    NOT_FOUND = 9
    INTERNAL = 10


class Error(Exception):
    """Any failure of this package: ``code`` (an :class:`ErrorCode`) and ``message`` (names the
    file, field or item at fault, as the C API's slf_last_error_message)."""

    def __init__(self, code, message):
        try:
            code = ErrorCode(code)
        except ValueError:
            pass
        self.code = code
        self.message = message
        name = _error_name(code)
        # The reader's own messages already begin with the code's name.
        super().__init__(message if message.startswith(name + ":") else f"{name}: {message}")


def _error_name(code):
    name = _capi.lib.slf_error_name(int(code))
    return name.decode() if name else str(code)


def _check(rc):
    if rc != 0:
        raise Error(rc, (_capi.lib.slf_last_error_message() or b"").decode("utf-8", "replace"))


def _bad(message):
    return Error(ErrorCode.INVALID_ARGUMENT, message)


_FILTERS = {"nearest": 0, "interpolated": 1}
_FRAMES = {"normalised": 0, "model": 1, "world": 2}
_MODES = {"mmap": 0, "pread": 1}


def _choice(table, value, what):
    if value not in table:
        raise _bad(f"unknown {what} {value!r} (one of {', '.join(table)})")
    return table[value]


def _vectors(a, what):
    """a as a C-contiguous float64 array of shape (..., 3)."""
    try:
        a = np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise _bad(f"{what}: not an array of numbers ({e})") from None
    if a.ndim == 0 or a.shape[-1] != 3:
        raise _bad(f"{what}: shape {a.shape} does not end in 3")
    return a


def _broadcast(*arrays):
    """The arrays of shape (..., 3) broadcast to one leading shape, flattened to (n, 3)."""
    try:
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    except ValueError as e:
        raise _bad(f"shapes do not broadcast: {e}") from None
    flat = [np.ascontiguousarray(np.broadcast_to(a, lead + (3,))).reshape(-1, 3) for a in arrays]
    return lead, flat


def _ptr(a, ctype):
    return a.ctypes.data_as(ctypes.POINTER(ctype))


@dataclasses.dataclass(frozen=True)
class FileHeader:
    """The file itself (spec/slf.md sections 2 and 3; C++ slf::FileHeader)."""
    path: str
    version: Tuple[int, int]
    file_size: int


FileInfo = FileHeader  # deprecated: the name before 1.1, kept for one release


@dataclasses.dataclass(frozen=True)
class FieldDescription:
    """What the field is (spec/slf.md section 5): its positional and directional spheres, coding,
    colour and placement. ``directional_width`` x ``directional_height`` are the samples of one
    directional sphere; ``world_transform`` is row-major 4 x 4."""
    vertex_count: int
    unit_count: int
    positional_kind: str  # "generated" or "explicit"
    positional_base: str  # "octahedron", "icosahedron" or "bipyramid16"
    positional_level: int
    directional_level: int
    directional_map: str  # "octahedral" or "equal-area"
    directional_width: int
    directional_height: int
    group_size: int
    vq: bool
    channels: int
    colour_space: str  # "srgb" or "linear"
    alpha_mode: str  # "none", "straight" or "premultiplied"
    centre: Tuple[float, float, float]
    radius: float
    world_transform: np.ndarray
    stated_alpha: float
    stated_beta: float
    stated_ratio: float


def _name(names, i):
    return names[i] if 0 <= i < len(names) else f"unknown ({i})"


@dataclasses.dataclass(frozen=True)
class ProxyHits:
    """Field.intersect_proxy's result, arrays of the rays' shape: ``hit`` (bool), ``t`` (along the
    direction as given; inf on a miss), ``points`` (model frame, (..., 3); NaN on a miss),
    ``triangles`` (index into the proxy's triangles; -1 on a miss)."""
    hit: np.ndarray
    t: np.ndarray
    points: np.ndarray
    triangles: np.ndarray


@dataclasses.dataclass(frozen=True)
class Issue:
    """One finding of :func:`validate`: the stable numbered code (spec/validator.md), its short
    name, severity ("fatal", "error" or "warning"), the byte offset of the field at fault and a
    message naming it."""
    code: int
    severity: str
    offset: int
    message: str
    name: str = ""


_OPTION_LIMITS = ("max_memory_bytes", "max_chunk_bytes", "max_vertices", "max_units", "max_triangles", "max_chunks",
                  "max_metadata_entries", "max_proxy_vertices", "max_proxy_triangles")


def open(path, mode="mmap", verify_checksums=True, eager=False, **limits) -> "Field":  # noqa: A001 (as io.open)
    """Opens the .slf file at ``path`` for reading.

    mode: "mmap" (map the file) or "pread" (read chunks on demand).
    verify_checksums: check each chunk's CRC as it is loaded (turn off for trusted files only).
    eager: load and check everything now, so that later calls never fail on the file's content.
    limits: what a hostile file may make the reader spend, any of max_memory_bytes,
      max_chunk_bytes, max_vertices, max_units, max_triangles, max_chunks, max_metadata_entries,
      max_proxy_vertices, max_proxy_triangles (defaults: the C API's slf_open_options_init;
      meanings: include/slf/limits.h). max_memory_bytes also bounds the decoding cursors, one
      per thread that looks up (vertex_count x 152 bytes each; x 428 once a cursor has served
      an interpolated lookup and its block memo fitted).
    """
    options = _capi.OpenOptions()
    _capi.lib.slf_open_options_init(ctypes.byref(options))
    options.mode = _choice(_MODES, mode, "mode")
    options.verify_checksums = 1 if verify_checksums else 0
    options.eager = 1 if eager else 0
    for key, value in limits.items():
        if key not in _OPTION_LIMITS:
            raise _bad(f"unknown option {key!r} (limits: {', '.join(_OPTION_LIMITS)})")
        if not isinstance(value, (int, np.integer)) or value < 0 or value >= 1 << 64 or \
                (key in ("max_chunks", "max_metadata_entries") and value >= 1 << 32):
            raise _bad(f"{key}: {value!r} is not a count in range")
        setattr(options, key, int(value))
    handle = ctypes.c_void_p()
    _check(_capi.lib.slf_open(os.fsencode(path), ctypes.byref(options), ctypes.byref(handle)))
    return Field(handle, os.fsdecode(path))


class Field:
    """An open .slf file (from :func:`slf.open`). Close it with :meth:`close` or a ``with`` block.

    Calls from several threads at once are safe: each thread gets its own decoding cursor.
    Closing while another thread is inside a call is not.
    """

    def __init__(self, handle, path):
        self._handle = handle
        self._lock = threading.Lock()
        self._local = threading.local()
        self._cursors = []
        info = _capi.FieldDescription()
        info.struct_size = ctypes.sizeof(info)
        _check(_capi.lib.slf_field_description_get(handle, ctypes.byref(info)))
        if info.struct_size != ctypes.sizeof(info):
            raise Error(ErrorCode.INTERNAL, f"slf_field_description is {info.struct_size} bytes in the library, "
                        f"{ctypes.sizeof(info)} here: the package and libslf.so differ in version")
        self.file_header = FileHeader(path, (info.version_major, info.version_minor), info.file_size)
        self.description = FieldDescription(
            vertex_count=info.vertex_count, unit_count=info.unit_count,
            positional_kind=_name(("generated", "explicit"), info.positional_kind),
            positional_base=_name(("octahedron", "icosahedron", "bipyramid16"), info.positional_base),
            positional_level=info.positional_level, directional_level=info.directional_level,
            directional_map=_name(("octahedral", "equal-area"), info.directional_map),
            directional_width=info.directional_width, directional_height=info.directional_height,
            group_size=info.group_size, vq=bool(info.vq), channels=info.channels,
            colour_space=_name(("srgb", "linear"), info.colour_space),
            alpha_mode=_name(("none", "straight", "premultiplied"), info.alpha_mode),
            centre=tuple(info.centre), radius=info.radius,
            world_transform=np.array(info.world_transform[:], dtype=np.float64).reshape(4, 4),
            stated_alpha=info.stated_alpha, stated_beta=info.stated_beta, stated_ratio=info.stated_ratio)
        self.metadata = self._read_metadata()

    # --- Lifetime.
    def close(self):
        """Releases the file; further calls raise :class:`Error`. Closing twice is harmless."""
        with self._lock:
            for c in self._cursors:
                _capi.lib.slf_cursor_destroy(c)
            self._cursors = []
            self._local = threading.local()
            if self._handle:
                _capi.lib.slf_close(self._handle)
                self._handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            if getattr(self, "_handle", None):
                self.close()
        except Exception:  # interpreter shutdown: the library may be gone already
            pass

    @property
    def file_info(self):
        """Deprecated: the name of :attr:`file_header` before 1.1, kept for one release."""
        return self.file_header

    def __repr__(self):
        d = self.description
        return (f"<slf.Field {self.file_header.path!r}: {d.vertex_count} vertices, directional level "
                f"{d.directional_level} ({d.directional_width} x {d.directional_height}), {d.channels} channels>")

    def _field(self):
        if not self._handle:
            raise Error(ErrorCode.INVALID_ARGUMENT, f"{self.file_header.path}: the field is closed")
        return self._handle

    def _cursor(self):
        """This thread's cursor (incremental decoding state), made on first use."""
        field = self._field()
        c = getattr(self._local, "cursor", None)
        if c is None:
            handle = ctypes.c_void_p()
            _check(_capi.lib.slf_cursor_create(field, ctypes.byref(handle)))
            with self._lock:
                self._cursors.append(handle)
            self._local.cursor = c = handle
        return field, c

    # --- Shape.
    @property
    def vertex_count(self) -> int:
        """Vertices of the positional sphere (one directional sphere each)."""
        return self.description.vertex_count

    @property
    def channels(self) -> int:
        """3 (RGB) or 4 (RGBA)."""
        return self.description.channels

    # --- Lookups.
    def lookup(self, vertices, directions, filter="nearest") -> np.ndarray:
        """Colours of ``vertices`` seen along ``directions``: uint8 RGBA of the broadcast shape + (4,).

        vertices: integer array (any shape) of vertex indices, 0 .. vertex_count - 1.
        directions: float array (..., 3), finite and non-zero (need not be unit length).
        filter: "nearest" (the sample of the cell holding the direction) or "interpolated".
        """
        f = _choice(_FILTERS, filter, "filter")
        v = np.asarray(vertices)
        if v.size == 0 and v.dtype == np.float64:  # [] has no integer type of its own
            v = v.astype(np.int64)
        if not np.issubdtype(v.dtype, np.integer):
            raise _bad(f"vertices: need integers, got {v.dtype}")
        if v.size and v.min() < 0:
            raise _bad(f"vertices: {int(v.min())} is negative")
        d = _vectors(directions, "directions")
        try:
            lead = np.broadcast_shapes(v.shape, d.shape[:-1])
        except ValueError as e:
            raise _bad(f"vertices {v.shape} and directions {d.shape} do not broadcast: {e}") from None
        out = np.empty(lead + (4,), dtype=np.uint8)
        if out.size == 0:
            return out
        field, cursor = self._cursor()
        if d.shape[:-1] == () and v.ndim == 1 and v.size > 1 and np.all(np.diff(v) == 1):
            # One direction, consecutive vertices (a parallel view): located once.
            _check(_capi.lib.slf_lookup_batch(field, cursor, _ptr(d, ctypes.c_double), int(v[0]), v.size, f,
                                              _ptr(out, ctypes.c_uint8)))
            return out
        vs = np.ascontiguousarray(np.broadcast_to(v, lead), dtype=np.uint64).reshape(-1)
        ds = np.ascontiguousarray(np.broadcast_to(d, lead + (3,))).reshape(-1, 3)
        _check(_capi.lib.slf_lookup_pairs(field, cursor, vs.size, _ptr(vs, ctypes.c_uint64),
                                          _ptr(ds, ctypes.c_double), f, _ptr(out, ctypes.c_uint8)))
        return out

    def ray(self, points, directions, filter="nearest") -> np.ndarray:
        """Colours of the rays through model-frame ``points`` along ``directions`` (the paper's
        rendering: p's positional triangle's three vertex samples, blended with p's barycentric
        weights). points and directions: (..., 3), broadcast. Returns uint8 (..., 4)."""
        f = _choice(_FILTERS, filter, "filter")
        lead, (p, d) = _broadcast(_vectors(points, "points"), _vectors(directions, "directions"))
        out = np.empty(lead + (4,), dtype=np.uint8)
        if out.size:
            field, cursor = self._cursor()
            _check(_capi.lib.slf_ray_batch(field, cursor, len(p), _ptr(p, ctypes.c_double),
                                           _ptr(d, ctypes.c_double), f, _ptr(out, ctypes.c_uint8)))
        return out

    def ray_through(self, points, directions, surface_points, filter="nearest", occlusion=True,
                    return_fell_back=False):
        """Depth-corrected rays (spec/viewer.md): the ray through ``points`` along ``directions``
        known to see the model-frame ``surface_points`` (e.g. :meth:`intersect_proxy`'s points).
        Each vertex of p's triangle looks up the direction of its line through x, so all three
        samples see x. occlusion: vertices whose segment to x the file's proxy blocks drop out
        (all blocked: the plain :meth:`ray`). Returns uint8 (..., 4), and with
        ``return_fell_back`` also a bool array, True where every vertex was occluded."""
        f = _choice(_FILTERS, filter, "filter")
        lead, (p, d, x) = _broadcast(_vectors(points, "points"), _vectors(directions, "directions"),
                                     _vectors(surface_points, "surface_points"))
        out = np.empty(lead + (4,), dtype=np.uint8)
        fell = np.zeros(lead, dtype=np.uint8)
        if out.size:
            field, cursor = self._cursor()
            _check(_capi.lib.slf_ray_through_batch(field, cursor, len(p), _ptr(p, ctypes.c_double),
                                                   _ptr(d, ctypes.c_double), _ptr(x, ctypes.c_double), f,
                                                   1 if occlusion else 0, _ptr(out, ctypes.c_uint8),
                                                   _ptr(fell, ctypes.c_uint8)))
        return (out, fell.astype(bool)) if return_fell_back else out

    def intersect_proxy(self, origins, directions) -> ProxyHits:
        """Where the model-frame rays origin + t * direction (t > 0) first meet the file's depth
        proxy (spec/slf.md section 11). A file without a proxy: every ray misses."""
        lead, (o, d) = _broadcast(_vectors(origins, "origins"), _vectors(directions, "directions"))
        n = len(o)
        hit = np.zeros(n, dtype=np.uint8)
        t = np.empty(n, dtype=np.float64)
        points = np.empty((n, 3), dtype=np.float64)
        tris = np.empty(n, dtype=np.uint64)
        if n:
            _check(_capi.lib.slf_proxy_intersect_batch(self._field(), n, _ptr(o, ctypes.c_double),
                                                       _ptr(d, ctypes.c_double), _ptr(hit, ctypes.c_uint8),
                                                       _ptr(t, ctypes.c_double), _ptr(points, ctypes.c_double),
                                                       _ptr(tris, ctypes.c_uint64)))
        triangles = np.where(hit != 0, tris, 0).astype(np.int64)
        triangles[hit == 0] = -1
        return ProxyHits(hit.astype(bool).reshape(lead), t.reshape(lead), points.reshape(lead + (3,)),
                         triangles.reshape(lead))

    # --- Whole images.
    def sphere(self, vertex) -> np.ndarray:
        """The vertex's directional sphere: uint8 (directional_height, directional_width, channels)."""
        d = self.description
        if not isinstance(vertex, (int, np.integer)) or vertex < 0:
            raise _bad(f"vertex: {vertex!r} is not a vertex index")
        out = np.empty((d.directional_height, d.directional_width, d.channels), dtype=np.uint8)
        _check(_capi.lib.slf_decode_sphere(self._field(), int(vertex), _ptr(out, ctypes.c_uint8), out.nbytes))
        return out

    def spheres(self, first=0, count=None) -> Iterator[Tuple[int, np.ndarray]]:
        """(vertex, sphere) for vertices first .. first + count - 1 (default: to the last), one at a
        time: memory stays at one sphere whatever the field's size (keep the arrays you need)."""
        end = self.vertex_count if count is None else first + count
        if first < 0 or end > self.vertex_count or end < first:
            raise Error(ErrorCode.OUT_OF_RANGE, f"spheres: {first} .. {end} outside 0 .. {self.vertex_count}")
        for v in range(first, end):
            yield v, self.sphere(v)

    # --- Geometry.
    def mesh(self, frame="model") -> Tuple[np.ndarray, np.ndarray]:
        """The positional mesh: vertices float32 (V, 3) in ``frame`` ("normalised": on the unit
        sphere, "model": centre + radius * v, "world": after the world transform) and triangles
        uint32 (T, 3), counter-clockwise seen from outside, in canonical order."""
        fr = _choice(_FRAMES, frame, "frame")
        field = self._field()
        nv, nt = ctypes.c_uint64(), ctypes.c_uint64()
        _check(_capi.lib.slf_mesh_counts(field, ctypes.byref(nv), ctypes.byref(nt)))
        vertices = np.empty((nv.value, 3), dtype=np.float32)
        triangles = np.empty((nt.value, 3), dtype=np.uint32)
        _check(_capi.lib.slf_mesh(field, fr, _ptr(vertices, ctypes.c_float), nv.value,
                                  _ptr(triangles, ctypes.c_uint32), nt.value))
        return vertices, triangles

    def proxy(self, frame="model") -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """The depth proxy (spec/slf.md section 11) as (vertices float32 (V, 3), triangles uint32
        (T, 3)) in ``frame``, or None if the file has none. Its origin: :meth:`proxy_origin`."""
        fr = _choice(_FRAMES, frame, "frame")
        field = self._field()
        info = _capi.ProxyInfo()
        info.struct_size = ctypes.sizeof(info)
        _check(_capi.lib.slf_field_proxy(field, ctypes.byref(info), fr, None, 0, None, 0))
        if not info.present:
            return None
        vertices = np.empty((info.vertex_count, 3), dtype=np.float32)
        triangles = np.empty((info.triangle_count, 3), dtype=np.uint32)
        _check(_capi.lib.slf_field_proxy(field, ctypes.byref(info), fr, _ptr(vertices, ctypes.c_float),
                                         info.vertex_count, _ptr(triangles, ctypes.c_uint32), info.triangle_count))
        return vertices, triangles

    def proxy_origin(self) -> Optional[str]:
        """Where the depth proxy came from ("unspecified", "visual-hull", "photo-consistent-hull",
        "user", "scene-surface"), or None if the file has none."""
        info = _capi.ProxyInfo()
        info.struct_size = ctypes.sizeof(info)
        _check(_capi.lib.slf_field_proxy(self._field(), ctypes.byref(info), 1, None, 0, None, 0))
        if not info.present:
            return None
        return _name(("unspecified", "visual-hull", "photo-consistent-hull", "user", "scene-surface"), info.origin)

    def _read_metadata(self) -> Dict[str, str]:
        field = self._field()
        out = {}
        for i in range(_capi.lib.slf_metadata_count(field)):
            k, v = ctypes.c_char_p(), ctypes.c_char_p()
            _check(_capi.lib.slf_metadata_at(field, i, ctypes.byref(k), ctypes.byref(v)))
            out[k.value.decode()] = v.value.decode()
        return out


def validate(path) -> List[Issue]:
    """Checks the file at ``path`` against spec/slf.md with the independent validator behind
    ``slf validate`` (spec/validator.md). Returns its issues (empty: the file is valid; warnings
    alone leave it valid). Raises :class:`Error` only when the file cannot be read."""
    try:
        v = _capi.validate_lib()
    except ImportError as e:  # a call's failure, not the import's: the reader itself works
        raise Error(ErrorCode.UNSUPPORTED, str(e)) from None
    text = ctypes.c_void_p()
    rc = v.slf_validate_json(os.fsencode(path), ctypes.byref(text))
    if rc != 0:
        raise Error(rc, (v.slf_validate_last_error_message() or b"").decode("utf-8", "replace"))
    try:
        report = json.loads(ctypes.string_at(text.value).decode("utf-8", "replace"))
    finally:
        v.slf_validate_free(text)
    return [Issue(code=i["code"], severity=i["severity"], offset=i["offset"], message=i["message"], name=i["name"])
            for f in report["files"] for i in f["issues"]]
