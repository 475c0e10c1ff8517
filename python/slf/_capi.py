"""ctypes declarations of the C APIs in reader/include/slf.h and validator/include/slf_validate.h.

The libraries are looked for, in order: in the directory named by the environment variable
SLF_LIBRARY_DIR; next to this file (``slf/_lib/``, where ``pip install`` puts copies when it
finds a build); where ``cmake --install`` put them (``slf/_install.py`` names the folder
relative to this one); then by the system loader (``libslf.so.1``).
"""

import ctypes
import os

_HERE = os.path.dirname(os.path.abspath(__file__))


def _load(soname):
    """The first of SLF_LIBRARY_DIR/soname, slf/_lib/soname, soname that loads."""
    candidates = []
    env = os.environ.get("SLF_LIBRARY_DIR")
    if env:
        candidates.append(os.path.join(env, soname))
    candidates.append(os.path.join(_HERE, "_lib", soname))
    try:
        from . import _install
        candidates.append(os.path.join(_HERE, _install.LIBRARY_DIR, soname))
    except ImportError:
        pass
    candidates.append(soname)
    errors = []
    for c in candidates:
        if os.sep in c and not os.path.exists(c):
            errors.append(c + ": no such file")
            continue
        try:
            return ctypes.CDLL(c)
        except OSError as e:
            errors.append(str(e))
    raise ImportError("slf: cannot load " + soname + " (set SLF_LIBRARY_DIR to the folder holding it, "
                      "e.g. build/release/lib); tried: " + "; ".join(errors))


c_double3 = ctypes.c_double * 3
_p = ctypes.POINTER
_u8p = _p(ctypes.c_uint8)
_dp = _p(ctypes.c_double)
_u64p = _p(ctypes.c_uint64)
_u32p = _p(ctypes.c_uint32)
_fp = _p(ctypes.c_float)


class OpenOptions(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_size_t), ("mode", ctypes.c_int), ("verify_checksums", ctypes.c_int),
                ("eager", ctypes.c_int), ("max_memory_bytes", ctypes.c_uint64), ("max_chunk_bytes", ctypes.c_uint64),
                ("max_vertices", ctypes.c_uint64), ("max_units", ctypes.c_uint64),
                ("max_triangles", ctypes.c_uint64), ("max_chunks", ctypes.c_uint32),
                ("max_metadata_entries", ctypes.c_uint32), ("max_proxy_vertices", ctypes.c_uint64),
                ("max_proxy_triangles", ctypes.c_uint64)]


class FieldDescription(ctypes.Structure):  # slf_field_description
    _fields_ = [("struct_size", ctypes.c_size_t), ("version_major", ctypes.c_uint16),
                ("version_minor", ctypes.c_uint16), ("file_size", ctypes.c_uint64),
                ("vertex_count", ctypes.c_uint64), ("unit_count", ctypes.c_uint64),
                ("positional_kind", ctypes.c_int), ("positional_base", ctypes.c_int),
                ("positional_level", ctypes.c_int), ("directional_level", ctypes.c_int),
                ("directional_map", ctypes.c_int), ("directional_width", ctypes.c_int),
                ("directional_height", ctypes.c_int), ("group_size", ctypes.c_int), ("vq", ctypes.c_int),
                ("channels", ctypes.c_int), ("colour_space", ctypes.c_int), ("alpha_mode", ctypes.c_int),
                ("centre", ctypes.c_double * 3), ("radius", ctypes.c_double),
                ("world_transform", ctypes.c_double * 16), ("stated_alpha", ctypes.c_double),
                ("stated_beta", ctypes.c_double), ("stated_ratio", ctypes.c_double)]


class ProxyInfo(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_size_t), ("present", ctypes.c_int), ("origin", ctypes.c_int),
                ("encoding", ctypes.c_int), ("vertex_count", ctypes.c_uint64), ("triangle_count", ctypes.c_uint64)]


def _declare(lib, name, restype, *argtypes):
    f = getattr(lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)


lib = _load("libslf.so.1")
_E = ctypes.c_int  # slf_error
_F = ctypes.c_void_p  # slf_field*
_C = ctypes.c_void_p  # slf_cursor*
_declare(lib, "slf_open_options_init", None, _p(OpenOptions))
_declare(lib, "slf_open", _E, ctypes.c_char_p, _p(OpenOptions), _p(ctypes.c_void_p))
_declare(lib, "slf_close", None, _F)
_declare(lib, "slf_last_error_message", ctypes.c_char_p)
_declare(lib, "slf_error_name", ctypes.c_char_p, _E)
_declare(lib, "slf_field_description_get", _E, _F, _p(FieldDescription))
_declare(lib, "slf_cursor_create", _E, _F, _p(ctypes.c_void_p))
_declare(lib, "slf_cursor_destroy", None, _C)
_declare(lib, "slf_lookup_batch", _E, _F, _C, _dp, ctypes.c_uint64, ctypes.c_uint64, ctypes.c_int, _u8p)
_declare(lib, "slf_lookup_pairs", _E, _F, _C, ctypes.c_uint64, _u64p, _dp, ctypes.c_int, _u8p)
_declare(lib, "slf_ray_batch", _E, _F, _C, ctypes.c_uint64, _dp, _dp, ctypes.c_int, _u8p)
_declare(lib, "slf_ray_through_batch", _E, _F, _C, ctypes.c_uint64, _dp, _dp, _dp, ctypes.c_int, ctypes.c_int,
         _u8p, _u8p)
_declare(lib, "slf_proxy_intersect_batch", _E, _F, ctypes.c_uint64, _dp, _dp, _u8p, _dp, _dp, _u64p)
_declare(lib, "slf_decode_sphere", _E, _F, ctypes.c_uint64, _u8p, ctypes.c_size_t)
_declare(lib, "slf_mesh_counts", _E, _F, _u64p, _u64p)
_declare(lib, "slf_mesh", _E, _F, ctypes.c_int, _fp, ctypes.c_uint64, _u32p, ctypes.c_uint64)
_declare(lib, "slf_field_proxy", _E, _F, _p(ProxyInfo), ctypes.c_int, _fp, ctypes.c_uint64, _u32p,
         ctypes.c_uint64)
_declare(lib, "slf_metadata_count", ctypes.c_uint64, _F)
_declare(lib, "slf_metadata_at", _E, _F, ctypes.c_uint64, _p(ctypes.c_char_p), _p(ctypes.c_char_p))

_validate_lib = None


def validate_lib():
    """libslf_validate.so.1, loaded on first use (only slf.validate needs it)."""
    global _validate_lib
    if _validate_lib is None:
        v = _load("libslf_validate.so.1")
        _declare(v, "slf_validate_json", ctypes.c_int, ctypes.c_char_p, _p(ctypes.c_void_p))
        _declare(v, "slf_validate_free", None, ctypes.c_void_p)
        _declare(v, "slf_validate_last_error_message", ctypes.c_char_p)
        _validate_lib = v
    return _validate_lib
