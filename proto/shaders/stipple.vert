// Stipple vertex shader: one instanced, camera-facing quad per hierarchy point.
// Contract: proto/shaders/README.md. No #version line: the host prepends its preamble.
// Common subset of GLSL 3.30 core and GLSL ES 3.00.

// Per vertex (divisor 0): the quad corner, one of (-1,-1), (1,-1), (-1,1), (1,1) (triangle strip).
in vec2 a_corner;
// Per instance (divisor 1): the hierarchy point.
in vec3 a_position;  // world
in vec3 a_normal;    // world, unit
in float a_radius;   // world; the point's spacing at its level

uniform mat4 u_view;             // world -> eye (rigid)
uniform mat4 u_projection;       // eye -> clip (perspective)
uniform vec3 u_camera_position;  // world
uniform vec2 u_viewport;         // framebuffer size in pixels (width, height)

uniform int u_light_count;           // 0..4
uniform vec3 u_light_dir[4];         // world, unit, pointing TOWARDS the light
uniform float u_light_intensity[4];  // Lambert weight of each light

uniform float u_gamma;       // darkness curve: tone = (1 - L)^gamma
uniform float u_saturation;  // maximum tone (ink fraction) in [0, 1]
uniform float u_max_size;    // maximum stipple diameter in pixels
uniform float u_fade;        // q > 1: fade range, ratio of point counts between levels

uniform int u_silhouettes;              // 1: silhouette enhancement on
uniform float u_silhouette_threshold;   // |N.V| below which a point is a silhouette point
uniform int u_cull_back;                // 1: drop points whose normal faces away from the camera

// ---- Tone from colour (issue 11; README "Tone and ink colour") --------------------------------
in float a_albedo;  // linear luminance of the surface colour, [0, 1] (hosts set 1 without colour)
in vec3 a_colour;   // sRGB-encoded surface colour, [0, 1]
uniform int u_tone;             // 0 lighting, 1 colour, 2 both: what the target darkness follows
uniform int u_ink_from_colour;  // 1: each stipple is drawn in its surface colour
uniform vec3 u_stipple_color;   // ink colour otherwise
flat out vec3 v_color;          // the stipple's ink colour

// The reflectance the target darkness is the complement of: lighting, albedo, or their product.
float tone_reflectance(float light) {
  if (u_tone == 1) return a_albedo;
  if (u_tone == 2) return light * a_albedo;
  return light;
}
// ---- end of the tone chunk ---------------------------------------------------------------------

out vec2 v_offset;   // fragment offset from the stipple centre, pixels
out float v_radius;  // drawn stipple radius, pixels (>= 0.5)
out float v_ink;     // ink scale: the antialiased dot carries exactly the ink of radius R

const float kHexCell = 0.8660254;  // sqrt(3)/2: cell area of a hexagonal packing of spacing 1
const float kMinForeshortening = 0.1;
const float kMinDrawRadius = 0.5;

// Area fraction of a stipple whose full-size tone is x times the desired tone (README, "tone").
float area_fraction(float x) {
  if (x <= 1.0) return 1.0;
  if (x >= u_fade) return 0.0;
  return (u_fade / x - 1.0) / (u_fade - 1.0);
}

void drop() {
  gl_Position = vec4(0.0, 0.0, 2.0, 1.0);  // outside the clip volume: nothing is rasterised
  v_offset = vec2(0.0);
  v_radius = 0.0;
  v_ink = 0.0;
  v_color = u_stipple_color;
}

void main() {
  vec3 to_eye = u_camera_position - a_position;
  float dist = length(to_eye);
  vec3 v = to_eye / max(dist, 1e-20);
  float cosv = dot(a_normal, v);
  if (u_cull_back == 1 && cosv < 0.0) {
    drop();
    return;
  }
  vec3 n = cosv < 0.0 ? -a_normal : a_normal;  // two-sided lighting when back points are drawn

  float light = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (i >= u_light_count) break;
    light += u_light_intensity[i] * max(dot(n, u_light_dir[i]), 0.0);
  }
  light = clamp(light, 0.0, 1.0);
  float desired = min(pow(1.0 - tone_reflectance(light), u_gamma), u_saturation);
  v_color = u_ink_from_colour == 1 ? a_colour : u_stipple_color;

  vec4 eye = u_view * vec4(a_position, 1.0);
  vec4 clip = u_projection * eye;
  if (clip.w <= 0.0) {
    drop();
    return;
  }
  float px_per_world = u_projection[1][1] * 0.5 * u_viewport.y / clip.w;
  float r_px = a_radius * px_per_world;
  float cell = kHexCell * r_px * r_px;                              // px^2 this point stands for
  float full_area = 3.14159265 * 0.25 * u_max_size * u_max_size;  // px^2 of a full stipple
  float tone_unforeshortened = full_area / max(cell, 1e-20);
  float tone = tone_unforeshortened / max(abs(cosv), kMinForeshortening);

  float g = area_fraction(tone / max(desired, 1e-6));
  if (u_silhouettes == 1) {
    float w = 1.0 - smoothstep(0.5 * u_silhouette_threshold, u_silhouette_threshold, abs(cosv));
    g = max(g, w * area_fraction(tone_unforeshortened));
  }
  if (g <= 0.0) {
    drop();
    return;
  }

  float radius = 0.5 * u_max_size * sqrt(g);
  float drawn = max(radius, kMinDrawRadius);
  // The antialiased dot, alpha clamp(drawn + 0.5 - d, 0, 1), integrates to pi (drawn^2 + 1/12):
  // scaled to pi radius^2, so the ink is the model's at every pixel size (a poster and its small
  // version match) and sub-pixel stipples fade continuously.
  v_ink = (radius * radius) / (drawn * drawn + 1.0 / 12.0);
  v_radius = drawn;
  float half_px = drawn + 1.0;                  // one pixel of antialiasing margin
  v_offset = a_corner * half_px;

  // Pull the stipple towards the eye by its own world radius so the depth pass (mesh drawn with a
  // polygon offset) does not cut it, even at grazing angles.
  vec3 pulled = eye.xyz + normalize(-eye.xyz) * (half_px / px_per_world);
  vec4 c = u_projection * vec4(pulled, 1.0);
  // Offset in pixels -> clip units, at the stipple's own w.
  c.xy += a_corner * half_px * 2.0 / u_viewport * c.w;
  gl_Position = c;
}
