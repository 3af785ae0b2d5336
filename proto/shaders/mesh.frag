// Mesh fragment shader: flat colour (depth pass in the paper colour, sharp edges in the stipple
// colour) or Lambert shading (thumbnail). Contract: proto/shaders/README.md.
in vec3 v_normal;

uniform vec3 u_color;
uniform int u_shaded;  // 1: Lambert shading of u_color with the lights below; 0: flat u_color
uniform int u_light_count;
uniform vec3 u_light_dir[4];
uniform float u_light_intensity[4];

out vec4 frag_color;

void main() {
  vec3 c = u_color;
  if (u_shaded == 1) {
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    float light = 0.0;
    for (int i = 0; i < 4; ++i) {
      if (i >= u_light_count) break;
      light += u_light_intensity[i] * max(dot(n, u_light_dir[i]), 0.0);
    }
    c *= 0.2 + 0.8 * clamp(light, 0.0, 1.0);
  }
  frag_color = vec4(c, 1.0);
}
