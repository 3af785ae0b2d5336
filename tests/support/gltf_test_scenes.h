#pragma once
// The glTF scenes of the scene tests, built in code with GltfDoc (see each for what it holds).
#include "gltf_writer.h"

namespace stipple::test {

// An open cylinder of radius 0.2 from y = 0 to y = 2 on two joints (root at the origin, the second
// at y = 1), weights blending over 0.8 <= y <= 1.2. Clip "bend" rotates the second joint from rest
// to 90 degrees about +z over 1 s (LINEAR), so the top ring's centre ends at (-1, 1, 0).
GltfDoc make_bending_cylinder();
inline constexpr int kCylinderSegments = 16, kCylinderRings = 21;  // ring i at y = i / 10

// "shell" (unit icosphere) and "heart" (icosphere of radius 0.5 inside it), each pulsing by one
// morph target that pushes its vertices outwards (shell by 15%, heart by 40%); clip "beat" (1 s)
// animates both weights (LINEAR): heart 0, 1, 0 at 0, 0.3, 0.6 s; shell 0, 1, 0 at 0, 0.5, 1 s.
GltfDoc make_heartbeat();

// "ball": a unit icosphere whose one morph target pushes every vertex out by half its radius; clip
// "inflate" (1 s, LINEAR) takes the weight from 0 to 1, so the ball ends at 1.5x its radius.
GltfDoc make_inflating_sphere();

// Three separate static objects: node "box" (cube, at x = -3), node "box" again (cube, at x = 0),
// and an unnamed node with mesh "ball" (icosphere, scaled 2) under a node "group" at x = 3; plus a
// node "wire" whose mesh has only a POINTS and a LINES primitive.
GltfDoc make_static_three();

// One triangle (0,0,0), (1,0,0), (0,1,0) on node "mover", with three clips animating its
// translation over keys at 0, 1 and 3 s: "linear" and "step" through (0,0,0), (1,0,0), (1,2,0);
// "cubic" through the same values with in-tangents (0,0,0), (1,1,0), (0,0,0) and out-tangents
// (2,0,0), (0,1,0), (0,0,0) per key.
GltfDoc make_keyed_triangle();

// Node "strip": a TRIANGLE_STRIP of 4 vertices (a unit quad, 2 triangles); node "fan": a
// TRIANGLE_FAN of a hexagon's centre and 6 corners plus the first again (6 triangles).
GltfDoc make_strip_and_fan();

}  // namespace stipple::test
