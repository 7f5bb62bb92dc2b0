#pragma once
// Private: the GLSL of the GL back end (gl_back_end.cpp). The CPU back end (soft_rasterizer.h,
// soft_shading.cpp) implements the same toon ramp; a change here needs the same change there.

namespace toonface::glsl {

// Vertex attributes: 0 position, 1 normal (rewritten per frame), 2 uv (static).
inline constexpr const char* kToonVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
uniform mat4 model_view;
uniform mat4 projection;
out vec3 v_normal;
out vec3 v_view;
out vec2 v_uv;
void main() {
  vec4 p = model_view * vec4(position, 1.0);
  v_view = p.xyz;
  v_normal = mat3(model_view) * normal;
  v_uv = uv;
  gl_Position = projection * p;
}
)";

// Toon ramp: two tones (lit, cool shadow) with a soft highlight band, a small specular spot and a
// faint rim; band edges are anti-aliased with fwidth so they stay clean at any size. Or, with toon 0,
// plain diffuse, or MToon's two tones. The material: base_factor times the texture (or base_color without
// one), alpha tested against cutoff when masked, unlit, emissive; a double-sided surface seen from behind has
// its normal reversed.
inline constexpr const char* kToonFragment = R"(#version 330 core
in vec3 v_normal;
in vec3 v_view;
in vec2 v_uv;
uniform sampler2D diffuse;
uniform int textured;
uniform vec3 base_color;
uniform vec4 base_factor;
uniform vec3 emissive;
uniform int unlit;
uniform int toon;
uniform float ambient;
uniform int masked;
uniform float cutoff;
uniform int double_sided;
uniform int mtoon;
uniform vec3 shade_color;
uniform float shade_lo;
uniform float shade_hi;
uniform vec3 light;
out vec4 color;
float band(float x, float edge) {
  float w = max(fwidth(x), 1e-3);
  return smoothstep(edge - w, edge + w, x);
}
void main() {
  vec4 texel = textured == 1 ? texture(diffuse, v_uv) : vec4(base_color, 1.0);
  vec4 albedo = base_factor * texel;
  if (masked == 1 && albedo.a < cutoff) discard;
  vec3 n = normalize(v_normal);
  vec3 v = normalize(-v_view);
  if (double_sided == 1 && dot(v_normal, -v_view) < 0.0) n = -n;
  float ndl = dot(n, light);
  vec3 c;
  if (unlit == 1) {
    c = albedo.rgb;
  } else if (toon == 1) {
    float lit = band(ndl, 0.02);
    float high = band(ndl, 0.8);
    vec3 shadow = albedo.rgb * vec3(0.80, 0.66, 0.68);  // warm shadow: skin stays skin
    c = mix(shadow, albedo.rgb, lit);
    c = mix(c, min(albedo.rgb * 1.05 + 0.025, vec3(1.0)), 0.5 * high);
    float spec = band(dot(n, normalize(light + v)), 0.985);
    c += vec3(0.10) * spec * lit;
    float rim = band(1.0 - max(dot(n, v), 0.0), 0.88);
    c = mix(c, c * 0.85 + vec3(0.15), 0.25 * rim * lit);
  } else if (mtoon == 1) {
    float t = clamp((ndl - shade_lo) / max(shade_hi - shade_lo, 1e-4), 0.0, 1.0);
    c = mix(shade_color * texel.rgb, albedo.rgb, t);
  } else {
    c = albedo.rgb * (ambient + (1.0 - ambient) * max(ndl, 0.0));
  }
  color = vec4(c + emissive, albedo.a);
}
)";

// Flat piece IDs for the hidden-part probes (see hidden_parts.h).
inline constexpr const char* kIdFragment = R"(#version 330 core
uniform vec4 id_color;
out vec4 color;
void main() { color = id_color; }
)";

}  // namespace toonface::glsl
