#!/usr/bin/env python3
"""glTF build time with colour against without (issue 11, docs/BENCHMARKS.md).

Writes the same 256 x 128 latitude-longitude sphere twice as a GLB: plain.glb (no material) and
tex.glb (TEXCOORD_0 and a baseColorTexture: a 1024 x 1024 checkerboard PNG in the buffer), then
runs `stipple build` on them alternately and prints the wall times, the peak RSS and the size of
hierarchy.drc and hierarchy.ply per point.
Usage: tests/bench/gltf_colour_bench.py BUILD_DIR [POINTS=200000] [RUNS=3]
"""
import json, math, os, struct, subprocess, sys, tempfile, time, zlib


def png(width, height, pixel):
    rows = b"".join(b"\0" + bytes(c for x in range(width) for c in pixel(x, y)) for y in range(height))
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows, 6)) + chunk(b"IEND", b""))


def sphere(lon=256, lat=128):
    pos, uv, idx = [], [], []
    for j in range(lat + 1):
        t = math.pi * j / lat
        for i in range(lon + 1):
            p = 2 * math.pi * i / lon
            pos += [math.sin(t) * math.cos(p), math.cos(t), -math.sin(t) * math.sin(p)]
            uv += [i / lon, j / lat]
    w = lon + 1
    for j in range(lat):
        for i in range(lon):
            a, b, c, d = j * w + i, j * w + i + 1, (j + 1) * w + i, (j + 1) * w + i + 1
            if j > 0:
                idx += [a, c, b]
            if j < lat - 1:
                idx += [b, c, d]
    return pos, uv, idx


def glb(pos, uv, idx, image):
    blob, views, accessors = b"", [], []
    def add(data, **acc):
        nonlocal blob
        blob += b"\0" * (-len(blob) % 4)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        blob += data
        if acc:
            accessors.append(dict(bufferView=len(views) - 1, **acc))
        return len(accessors) - 1 if acc else len(views) - 1
    n = len(pos) // 3
    attrs = {"POSITION": add(struct.pack(f"<{len(pos)}f", *pos), componentType=5126, count=n, type="VEC3",
                             min=[min(pos[k::3]) for k in range(3)], max=[max(pos[k::3]) for k in range(3)])}
    prim = {"attributes": attrs,
            "indices": add(struct.pack(f"<{len(idx)}I", *idx), componentType=5125, count=len(idx), type="SCALAR")}
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"mesh": 0, "name": "ball"}], "meshes": [{"primitives": [prim]}]}
    if image:
        attrs["TEXCOORD_0"] = add(struct.pack(f"<{len(uv)}f", *uv), componentType=5126, count=n, type="VEC2")
        doc["images"] = [{"bufferView": add(image), "mimeType": "image/png"}]
        doc["textures"] = [{"source": 0}]
        doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        prim["material"] = 0
    doc["accessors"], doc["bufferViews"] = accessors, views
    blob += b"\0" * (-len(blob) % 4)
    doc["buffers"] = [{"byteLength": len(blob)}]
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    return (struct.pack("<III", 0x46546C67, 2, 28 + len(text) + len(blob)) + struct.pack("<II", len(text), 0x4E4F534A)
            + text + struct.pack("<II", len(blob), 0x004E4942) + blob)


def main():
    build = sys.argv[1]
    points = int(sys.argv[2]) if len(sys.argv) > 2 else 200000
    runs = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    work = tempfile.mkdtemp(prefix="gltf_colour_bench_")
    pos, uv, idx = sphere()
    checker = png(1024, 1024, lambda x, y: (0, 0, 0) if (x // 128 + y // 128) % 2 else (255, 255, 255))
    for name, image in (("plain", None), ("tex", checker)):
        with open(os.path.join(work, name + ".glb"), "wb") as f:
            f.write(glb(pos, uv, idx, image))
    print(f"sphere: {len(pos) // 3} vertices, {len(idx) // 3} triangles; {points} points; in {work}")
    results = {"plain": [], "tex": []}
    for _ in range(runs):
        for name in results:
            out = os.path.join(work, name)
            cmd = ["/usr/bin/time", "-f", "%M", os.path.join(build, "worker/stipple"), "build",
                   os.path.join(work, name + ".glb"), "-o", out, "--points", str(points), "--seed", "1",
                   "--threads", "2"]
            start = time.monotonic()
            r = subprocess.run(cmd, capture_output=True, text=True, check=True)
            wall = time.monotonic() - start
            rss = int(r.stderr.strip().splitlines()[-1]) / 1024
            results[name].append((wall, rss))
    for name, rs in results.items():
        obj = os.path.join(work, name, "objects/0")
        drc, ply = (os.path.getsize(os.path.join(obj, f)) for f in ("hierarchy.drc", "hierarchy.ply"))
        n = json.load(open(os.path.join(work, name, "scene.json")))["points"]
        walls = ", ".join(f"{w:.2f}" for w, _ in rs)
        print(f"{name}: wall {walls} s, mean {sum(w for w, _ in rs) / len(rs):.2f} s, peak RSS "
              f"{max(m for _, m in rs):.0f} MB, {n} points, hierarchy.drc {drc} B, hierarchy.ply {ply} B")
    mean = {k: sum(w for w, _ in v) / len(v) for k, v in results.items()}
    print(f"with colour / without: {mean['tex'] / mean['plain']:.3f}x")


if __name__ == "__main__":
    main()
