"""The slf Python package against the conformance vectors in spec/vectors/ (their README.md
describes the JSON): every sample of every sphere, every lookup (nearest and interpolated, tie
directions included), the description, the mesh, and the tie cells of cells.json wherever a
vector field has that map and level."""
import glob
import json
import os

import numpy as np
import pytest

import slf

VECTORS = os.environ.get("SLF_VECTORS_DIR",
                         os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "spec", "vectors"))
FIELDS = sorted(glob.glob(os.path.join(VECTORS, "*.json")))
FIELDS = [p for p in FIELDS if os.path.basename(p) != "cells.json"]
pytestmark = pytest.mark.skipif(not FIELDS, reason=f"no conformance vectors in {VECTORS} (spec/vectors/)")

_MAPS = ("octahedral", "equal-area")


def _crc32c_table():
    table = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
        table.append(c)
    return table


_CRC32C = _crc32c_table()


def crc32c(data):
    """CRC-32C (Castagnoli, reflected, init and final xor 0xffffffff; spec/slf.md section 1)."""
    c = 0xFFFFFFFF
    t = _CRC32C
    for b in data:
        c = t[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


def hexfloats(values):
    return np.array([[float.fromhex(x) for x in v] for v in values], dtype=np.float64)


def load(path):
    with open(path) as f:
        expected = json.load(f)
    return expected, os.path.join(VECTORS, expected["file"])


def test_crc32c_is_castagnoli():
    assert crc32c(b"123456789") == 0xE3069283  # the standard check value


@pytest.mark.parametrize("path", FIELDS, ids=[os.path.basename(p) for p in FIELDS])
def test_a_vector_field_reads_as_expected(path):
    expected, slf_path = load(path)
    assert [i for i in slf.validate(slf_path) if i.severity != "warning"] == []
    for mode in ("mmap", "pread"):
        with slf.open(slf_path, mode=mode) as field:
            d, want = field.description, expected["description"]
            assert field.file_header.version == (expected["header"]["version_major"], expected["header"]["version_minor"])
            assert field.file_header.file_size == expected["header"]["file_size"]
            assert (d.positional_level, d.directional_level, d.group_size, d.vq, d.channels) == \
                (want["positional_level"], want["directional_level"], want["group_size"], bool(want["vq"]),
                 want["channels"])
            assert (d.vertex_count, d.unit_count, d.directional_width, d.directional_height) == \
                (want["vertex_count"], want["unit_count"], want["width"], want["height"])
            assert d.directional_map == _MAPS[want["directional_map"]]
            assert d.positional_base == ("octahedron", "icosahedron", "bipyramid16")[want["positional_base"]]
            assert d.alpha_mode == ("none", "straight", "premultiplied")[want["alpha_mode"]]
            assert d.centre == tuple(float.fromhex(x) for x in want["centre"])
            assert d.radius == float.fromhex(want["radius"])
            # Every sphere, byte for byte (the CRC over all of it; the bytes where given).
            assert [s["vertex"] for s in expected["spheres"]] == list(range(d.vertex_count))
            for s, (v, image) in zip(expected["spheres"], field.spheres()):
                raw = image.tobytes()
                assert f"0x{crc32c(raw):08x}" == s["crc32c"], f"vertex {v}"
                if "samples" in s:
                    assert raw.hex() == s["samples"], f"vertex {v}"
                else:
                    assert raw[:256 * d.channels].hex() == s["samples_0_255"], f"vertex {v}"
            # Every lookup, all vertices at once per filter; the nearest one is its cell's sample.
            directions = hexfloats([q["direction"] for q in expected["lookups"]])
            all_v = np.arange(d.vertex_count)[:, None]
            for filt in ("nearest", "interpolated"):
                got = field.lookup(all_v, directions[None, :], filt)[..., :d.channels]  # (V, D, C)
                want_values = np.array([q[filt] for q in expected["lookups"]], dtype=np.uint8)  # (D, V, C)
                mismatch = np.argwhere(np.any(got != want_values.transpose(1, 0, 2), axis=-1))
                assert mismatch.size == 0, f"{filt}: (vertex, direction) {mismatch[:5].tolist()} differ"
            for q, w in zip(expected["lookups"], directions):
                row, col = q["nearest_cell"]
                cell = np.array([field.sphere(v)[row, col] for v in range(d.vertex_count)])
                assert np.array_equal(field.lookup(np.arange(d.vertex_count), w, "nearest")[:, :d.channels], cell)
            # The mesh as the reader presents it (regenerated where the file leaves it out).
            vertices, triangles = field.mesh("normalised")
            assert np.array_equal(vertices.astype(np.float64), hexfloats(expected["mesh"]["vertices"]))
            assert np.array_equal(triangles, np.array(expected["mesh"]["triangles"], dtype=np.uint32))


def test_tie_directions_find_the_expected_cells():
    """cells.json's leaf cells, through nearest lookups of the vector fields whose map and level
    they list: lookup(v, direction) must be sphere(v) at that cell, for every vertex."""
    cells_path = os.path.join(VECTORS, "cells.json")
    if not os.path.exists(cells_path):
        pytest.skip(f"no {cells_path}")
    with open(cells_path) as f:
        cells = json.load(f)
    directions = hexfloats([c["direction"] for c in cells["directions"]])
    checked = 0
    for path in FIELDS:
        _, slf_path = load(path)
        with slf.open(slf_path) as field:
            d = field.description
            key = d.directional_map.replace("-", "_")
            level = cells["levels"].index(d.directional_level)
            spheres = np.stack([image for _, image in field.spheres()])  # (V, h, w, C)
            got = field.lookup(np.arange(d.vertex_count)[:, None], directions[None, :], "nearest")[..., :d.channels]
            for j, c in enumerate(cells["directions"]):
                row, col = c[key]["cells"][level]
                assert np.array_equal(got[:, j], spheres[:, row, col]), \
                    f"{os.path.basename(slf_path)}: direction {c['direction']} not cell {(row, col)}"
                checked += 1
    assert checked > 0
