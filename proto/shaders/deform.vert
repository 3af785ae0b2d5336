// Scene deformation pass (proto/scene-format.md, "Rendering"; contract in README.md, "Deformed
// points"): one vertex per hierarchy point, captured by transform feedback (no rasterisation).
// A point is put at its face's deformed corners interpolated by (u, v), gets the deformed face's
// unit normal, and its radius scaled by the face's area stretch sqrt(A_now / A_rest); the outputs
// feed stipple.vert's a_position, a_normal and a_radius unchanged.
// No #version line: the host prepends its preamble. Common subset of GLSL 3.30 and GLSL ES 3.00.

in float a_face;  // the point's face in u_corners (exact below 2^24)
in vec2 a_uv;     // barycentrics on it
in float a_radius;  // rest radius, world
in float a_side;  // +1, or -1 when the hierarchy's normals point against the face's winding

// Three texels per face f at (3 * (f % 1024) + c, f / 1024): corner c's deformed world position in
// xyz; texel 0 holds twice the face's rest area in w.
uniform highp sampler2D u_corners;

out vec3 v_position;
out vec3 v_normal;
out float v_radius;

const int kCornerColumns = 1024;

vec4 deformed_corner(int f, int c) {
  return texelFetch(u_corners, ivec2(3 * (f % kCornerColumns) + c, f / kCornerColumns), 0);
}

void main() {
  int f = int(a_face + 0.5);
  vec4 a = deformed_corner(f, 0);
  vec3 b = deformed_corner(f, 1).xyz, c = deformed_corner(f, 2).xyz;
  v_position = (1.0 - a_uv.x - a_uv.y) * a.xyz + a_uv.x * b + a_uv.y * c;
  vec3 n = cross(b - a.xyz, c - a.xyz);
  float twice_area = length(n);
  v_normal = twice_area > 0.0 ? a_side * n / twice_area : vec3(0.0, 0.0, 1.0);
  v_radius = a.w > 0.0 ? a_radius * sqrt(twice_area / a.w) : a_radius;
  gl_Position = vec4(v_position, 1.0);
}
