"""Renders one view of an .slf field with numpy and writes it as a PNG:
python3 render_view.py FIELD.slf OUT.png [SIZE]. Camera on the +z side, looking at the centre."""
import struct, sys, zlib
import numpy as np
import slf

def write_png(path, rgb):  # 8-bit RGB, no filtering: the format's minimum
    h, w, _ = rgb.shape
    raw = b"".join(b"\0" + rgb[y].tobytes() for y in range(h))
    chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))

size = int(sys.argv[3]) if len(sys.argv) > 3 else 128
with slf.open(sys.argv[1]) as field:
    c, r = np.array(field.description.centre), field.description.radius
    eye = c + np.array([0.0, 0.0, 3.0 * r])
    u, v = np.meshgrid(np.linspace(-0.45, 0.45, size), np.linspace(0.45, -0.45, size))
    d = np.stack([u, v, -np.ones_like(u)], axis=-1).reshape(-1, 3)  # one ray per pixel
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    b = d @ (eye - c)                                   # where the ray enters the sphere:
    disc = b * b - (np.dot(eye - c, eye - c) - r * r)   # |eye + t d - c| = r
    i = np.flatnonzero(disc > 0)
    p = eye + (-b[i] - np.sqrt(disc[i]))[:, None] * d[i]
    image = np.full((size * size, 3), 40, np.uint8)     # background
    image[i] = field.ray(p, d[i], "interpolated")[:, :3]
    hits = field.intersect_proxy(p, d[i])               # sharper where the depth proxy is hit
    h = hits.hit
    image[i[h]] = field.ray_through(p[h], d[i][h], hits.points[h], "interpolated")[:, :3]
    write_png(sys.argv[2], image.reshape(size, size, 3))
print(f"wrote {sys.argv[2]} ({size} x {size})")
