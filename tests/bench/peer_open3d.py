#!/usr/bin/python3
"""Open3D's Poisson-disk sampling (Yuksel's sample elimination) as a benchmark contestant.

usage: /usr/bin/python3 peer_open3d.py MESH OUT.ply POINTS SEED

Writes the points in Open3D's output order as a binary PLY. Needs Debian's python3-open3d, so run
it with /usr/bin/python3 (a pyenv python3 on PATH does not see Debian's packages).
"""
import sys

import open3d as o3d


def main() -> int:
    if len(sys.argv) != 5:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    mesh_path, out_path, points, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    mesh = o3d.io.read_triangle_mesh(mesh_path)
    if len(mesh.triangles) == 0:
        print(f"peer_open3d: {mesh_path}: no triangles read", file=sys.stderr)
        return 2
    o3d.utility.random.seed(seed)
    cloud = mesh.sample_points_poisson_disk(number_of_points=points)
    if not o3d.io.write_point_cloud(out_path, cloud, write_ascii=False):
        print(f"peer_open3d: {out_path}: cannot write", file=sys.stderr)
        return 1
    print(f'{{"points": {len(cloud.points)}}}')
    return 0


if __name__ == "__main__":
    sys.exit(main())
