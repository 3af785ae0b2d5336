// Stipple fragment shader: a round, antialiased dot. Contract: proto/shaders/README.md.
in vec2 v_offset;
in float v_radius;
in float v_ink;
flat in vec3 v_color;  // the ink colour (u_stipple_color, or the surface colour: stipple.vert)

out vec4 frag_color;

void main() {
  float d = length(v_offset);
  float alpha = clamp(v_radius + 0.5 - d, 0.0, 1.0) * v_ink;
  if (alpha <= 0.0) discard;
  frag_color = vec4(v_color, alpha);
}
