// Mesh vertex shader: the depth pass, the shaded thumbnail and the sharp-edge lines.
// Contract: proto/shaders/README.md.
in vec3 a_position;  // world
in vec3 a_normal;    // world, unit (unused for the depth pass and the lines)

uniform mat4 u_view;
uniform mat4 u_projection;

out vec3 v_normal;

void main() {
  v_normal = a_normal;
  gl_Position = u_projection * (u_view * vec4(a_position, 1.0));
}
