"""The slf Python package against the C API's sample field (conftest.py)."""
import os
import struct
import subprocess
import sys
import threading
import zlib

import numpy as np
import pytest

import slf

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "python", "examples", "render_view.py")


def directions(n, seed=1):
    """n directions: random ones plus the octant planes, the poles and denormal components."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d[::7, 0] = 0.0
    d[::11] = [0.0, 0.0, 1.0]
    d[1::11] = [0.0, 0.0, -1.0]
    d[::13, 1] = 5e-324
    return d


def test_description_file_info_and_metadata(field, sample_path):
    d = field.description
    assert (d.vertex_count, d.positional_base, d.positional_level, d.positional_kind) == (18, "octahedron", 1, "generated")
    assert (d.directional_level, d.directional_width, d.directional_height) == (4, 64, 32)
    assert (d.channels, d.group_size, d.radius, d.centre) == (3, 2, 2.0, (0.0, 0.0, 0.0))
    assert np.array_equal(d.world_transform, np.eye(4))
    assert field.file_header.version == (1, 0)
    assert field.file_header.file_size == os.path.getsize(sample_path)
    assert field.metadata == {"creator": "slf_make_sample_field"}
    assert "18 vertices" in repr(field)


def test_open_modes_limits_and_errors(sample_path):
    with slf.open(sample_path, mode="pread", eager=True) as f, slf.open(sample_path) as g:
        w = directions(50)
        assert np.array_equal(f.lookup(np.arange(18)[:, None], w), g.lookup(np.arange(18)[:, None], w))
        assert np.array_equal(f.sphere(5), g.sphere(5))
    with pytest.raises(slf.Error) as e:
        slf.open(sample_path, max_vertices=17)
    assert e.value.code == slf.ErrorCode.LIMIT_EXCEEDED and "17" in e.value.message
    # Each thread's cursor (18 vertices x 152 bytes) counts against max_memory_bytes too.
    with slf.open(sample_path, max_memory_bytes=2000) as tight, pytest.raises(slf.Error) as e:
        tight.lookup([0], [[0.0, 0.0, -1.0]])
    assert e.value.code == slf.ErrorCode.LIMIT_EXCEEDED and "LookupCursor" in e.value.message
    assert "max_memory_bytes" in e.value.message
    with pytest.raises(slf.Error) as e:
        slf.open("/nonexistent/x.slf")
    assert e.value.code == slf.ErrorCode.IO and "x.slf" in str(e.value)
    for bad in ({"mode": "mmmap"}, {"max_vertex": 3}, {"max_chunks": -1}, {"max_chunks": 1 << 40}):
        with pytest.raises(slf.Error) as e:
            slf.open(sample_path, **bad)
        assert e.value.code == slf.ErrorCode.INVALID_ARGUMENT


def test_sphere_and_the_iterator(field):
    s = field.sphere(3)
    assert s.shape == (32, 64, 3) and s.dtype == np.uint8
    assert not np.array_equal(s, field.sphere(4))
    seen = 0
    for v, image in field.spheres():
        assert v == seen and np.array_equal(image, field.sphere(v))
        seen += 1
    assert seen == field.vertex_count
    assert [v for v, _ in field.spheres(16)] == [16, 17]
    with pytest.raises(slf.Error) as e:
        field.sphere(18)
    assert e.value.code == slf.ErrorCode.OUT_OF_RANGE
    with pytest.raises(slf.Error):
        list(field.spheres(10, 9))


def test_nearest_lookups_read_the_vertexs_own_sphere(field):
    w = directions(2000)
    for v in (0, 7, 17):
        got = field.lookup(v, w, "nearest")
        assert got.shape == (2000, 4) and np.all(got[:, 3] == 255)
        pixels = {tuple(p) for p in field.sphere(v).reshape(-1, 3)}
        assert all(tuple(c[:3]) in pixels for c in got), f"vertex {v}: a colour not in its sphere"


def test_lookup_broadcasts_and_its_fast_path_agrees(field):
    w = directions(300)
    all_v = np.arange(field.vertex_count)
    for filt in ("nearest", "interpolated"):
        grid = field.lookup(all_v[:, None], w[None, :], filt)  # (18, 300, 4) through slf_lookup_pairs
        assert grid.shape == (18, 300, 4)
        for j in (0, 11, 12, 13, 299):
            fast = field.lookup(all_v, w[j], filt)  # consecutive vertices, one direction: slf_lookup_batch
            assert np.array_equal(fast, grid[:, j])
        assert np.array_equal(field.lookup(np.uint16(4), w[5], filt), grid[4, 5])
    assert field.lookup([], np.zeros((0, 3))).shape == (0, 4)


def test_ray_at_a_vertex_is_that_vertexs_lookup(field):
    vn, _ = field.mesh("normalised")
    c, r = np.array(field.description.centre), field.description.radius
    w = directions(18, seed=3)
    p = c + r * vn.astype(np.float64)
    assert np.array_equal(field.ray(p, w), field.lookup(np.arange(18), w))
    # ray_through with x on the ray itself: every vertex's line through x is the ray.
    assert np.array_equal(field.ray_through(p, w, p + 0.5 * w, occlusion=False), field.lookup(np.arange(18), w))
    # Broadcast: one point, many directions.
    assert field.ray(p[0], w).shape == (18, 4)


def test_depth_proxy_hits_and_depth_corrected_rays(field):
    pv, pt = field.proxy()
    assert pv.shape == (4, 3) and pt.shape == (4, 3) and field.proxy_origin() == "user"
    rng = np.random.default_rng(7)
    origins = np.column_stack([rng.uniform(-0.3, 0.3, 200), rng.uniform(-0.3, 0.3, 200), np.full(200, 10.0)])
    down = np.array([0.0, 0.0, -1.0])
    hits = field.intersect_proxy(origins, down)
    assert hits.hit.all() and np.all(hits.triangles >= 0)
    # Each hit lies on its triangle's plane, straight below its origin, above the base z = 0.
    a, b, cc = (pv[pt[hits.triangles, k]].astype(np.float64) for k in range(3))
    n = np.cross(b - a, cc - a)
    assert np.allclose(np.einsum("ij,ij->i", hits.points - a, n), 0.0, atol=1e-5)
    assert np.allclose(hits.points[:, :2], origins[:, :2]) and np.all(hits.points[:, 2] > 0)
    assert np.allclose(hits.t, 10.0 - hits.points[:, 2])
    away = field.intersect_proxy(origins, -down)
    assert not away.hit.any() and np.isinf(away.t).all() and np.isnan(away.points).all()
    assert np.all(away.triangles == -1)
    # Depth-corrected rays through the hits: shapes and the fell-back flags (the vertices lie on the
    # sphere, the tetrahedron below them: some see x, none is blocked at every corner).
    r = field.description.radius
    p = origins.copy()
    p[:, 2] = np.sqrt(r * r - (p[:, :2] ** 2).sum(axis=1))
    rgba, fell = field.ray_through(p, down, hits.points, "interpolated", return_fell_back=True)
    assert rgba.shape == (200, 4) and fell.shape == (200,) and not fell.any()
    plain = field.ray_through(p, down, hits.points, "interpolated", occlusion=False)
    assert plain.shape == (200, 4) and np.mean(np.all(plain == rgba, axis=1)) > 0.5
    assert not np.array_equal(rgba, field.ray(p, down, "interpolated"))


def test_mesh(field):
    vn, tris = field.mesh("normalised")
    vm, tris_m = field.mesh("model")
    vw, _ = field.mesh("world")
    assert vn.shape == (18, 3) and vn.dtype == np.float32 and tris.shape == (32, 3) and tris.dtype == np.uint32
    assert np.array_equal(tris, tris_m) and tris.max() == 17
    assert np.allclose(np.linalg.norm(vn, axis=1), 1.0, atol=1e-6)
    assert np.allclose(vm, 2.0 * vn) and np.allclose(vw, vm)
    a, b, c = (vn[tris[:, k]].astype(np.float64) for k in range(3))
    assert np.all(np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0)  # counter-clockwise outside


def test_errors_are_one_type_with_code_and_message(field):
    w = directions(10)
    vs = np.arange(10)
    vs[6] = 18
    with pytest.raises(slf.Error) as e:
        field.lookup(vs, w)
    assert e.value.code == slf.ErrorCode.OUT_OF_RANGE and "item 6" in e.value.message
    bad = w.copy()
    bad[4] = 0.0
    with pytest.raises(slf.Error) as e:
        field.ray(np.ones((10, 3)), bad)
    assert e.value.code == slf.ErrorCode.INVALID_ARGUMENT and "item 4" in e.value.message
    for call in (lambda: field.lookup(0, w, "cubic"), lambda: field.lookup(-1, w), lambda: field.lookup(0.5, w),
                 lambda: field.lookup(0, [1.0, 2.0]), lambda: field.ray(np.ones((3, 3)), np.ones((4, 3))),
                 lambda: field.mesh("screen"), lambda: field.ray([[1, 2, "x"]], w)):
        with pytest.raises(slf.Error) as e:
            call()
        assert e.value.code == slf.ErrorCode.INVALID_ARGUMENT
    field.close()
    field.close()
    with pytest.raises(slf.Error) as e:
        field.lookup(0, w)
    assert "closed" in e.value.message


def test_threads_share_a_field(field):
    w = directions(500, seed=5)
    all_v = np.arange(field.vertex_count)[:, None]
    want = field.lookup(all_v, w, "interpolated")
    results = [None] * 4

    def work(k):
        results[k] = [field.lookup(all_v, w, "interpolated") for _ in range(3)]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(r, want) for rs in results for r in rs)


def test_validate(sample_path, tmp_path):
    assert slf.validate(sample_path) == []
    data = bytearray(open(sample_path, "rb").read())
    data[len(data) // 2] ^= 0x5A  # inside a chunk: its CRC no longer matches
    broken = tmp_path / "broken.slf"
    broken.write_bytes(bytes(data))
    issues = slf.validate(broken)
    assert issues and all(isinstance(i.code, int) and i.severity in ("fatal", "error", "warning") for i in issues)
    assert any(i.severity != "warning" for i in issues)
    assert all(0 <= i.offset <= len(data) and i.message for i in issues)
    with pytest.raises(slf.Error) as e:
        slf.validate(tmp_path / "missing.slf")
    assert e.value.code == slf.ErrorCode.IO and "missing.slf" in e.value.message


def test_validate_without_its_library_raises_the_one_error_type(sample_path, tmp_path):
    # Nowhere to find libslf_validate.so.1 (an empty SLF_LIBRARY_DIR and package folder; no
    # system-wide copy on a test machine): the call fails as slf.Error, the reader goes on. In a
    # fresh process: dlopen would return a copy this one has loaded already.
    code = ("import sys, slf, slf._capi\n"
            "slf._capi._HERE = sys.argv[2]\n"
            "try:\n"
            "    slf.validate(sys.argv[1])\n"
            "except slf.Error as e:\n"
            "    print(e.code.name, e.message)\n"
            "print(slf.open(sys.argv[1]).sphere(0).shape)\n")
    env = dict(os.environ, SLF_LIBRARY_DIR=str(tmp_path))
    if "SLF_LIBRARY_DIR" in os.environ:  # the reader itself from where this run finds it
        os.symlink(os.path.join(os.environ["SLF_LIBRARY_DIR"], "libslf.so.1"), tmp_path / "libslf.so.1")
    out = subprocess.run([sys.executable, "-c", code, sample_path, str(tmp_path)], env=env, check=True,
                         capture_output=True, text=True).stdout.splitlines()
    assert out[0].startswith("UNSUPPORTED ") and "libslf_validate.so.1" in out[0]
    assert out[1] == "(32, 64, 3)"


def test_the_example_writes_a_png_of_the_view(sample_path, tmp_path):
    out = tmp_path / "view.png"
    subprocess.run([sys.executable, EXAMPLE, sample_path, str(out), "48"], check=True, capture_output=True)
    png = out.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", png[16:24]) == (48, 48)
    (length,) = struct.unpack(">I", png[33:37])
    assert png[37:41] == b"IDAT"
    raw = np.frombuffer(zlib.decompress(png[41:41 + length]), np.uint8).reshape(48, 1 + 48 * 3)
    image = raw[:, 1:].reshape(48, 48, 3)
    assert np.all(image[0, 0] == 40) and not np.all(image[24, 24] == 40)  # background corner, field centre


@pytest.mark.skipif("SLF_EXPECT_INSTALLED" not in os.environ, reason="only for the installed package")
def test_the_installed_package_uses_its_bundled_libraries():
    venv = os.path.realpath(os.environ["SLF_EXPECT_INSTALLED"])
    assert os.path.realpath(slf.__file__).startswith(venv + os.sep)
    assert os.path.realpath(slf._capi.lib._name).startswith(os.path.join(os.path.dirname(os.path.realpath(slf.__file__)), "_lib"))
