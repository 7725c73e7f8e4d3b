"""GLSL 3.30 core sources for the view's programs.

Lighting is one scalar per fragment (hemisphere + Lambert, at most 1), so a
lit limb keeps its base colour's hue and only its brightness varies: the
pixel tests compare chromaticity, and nothing ever clips to white.
"""
from __future__ import annotations

_LIT_FRAGMENT = """
#version 330 core
in vec3 v_normal;
in vec3 v_colour;
uniform vec3 u_light;          // unit vector towards the key light
out vec4 frag;
void main() {
    vec3 n = normalize(v_normal);
    float hemi = 0.5 + 0.5 * n.y;                 // sky above, ground below
    float lambert = max(dot(n, u_light), 0.0);
    frag = vec4(v_colour * (0.30 + 0.20 * hemi + 0.50 * lambert), 1.0);
}
"""

LIMB_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_unit;     // (cos, sin, z) of a unit cylinder, z in [0, 1]
layout(location = 1) in vec3 i_a;
layout(location = 2) in vec3 i_b;
layout(location = 3) in vec2 i_radius;   // radius at a, at b
layout(location = 4) in vec3 i_colour;
uniform mat4 u_vp;
out vec3 v_normal;
out vec3 v_colour;
void main() {
    vec3 axis = i_b - i_a;
    float len = max(length(axis), 1e-6);
    vec3 w = axis / len;
    vec3 helper = abs(w.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 u = normalize(cross(helper, w));
    vec3 v = cross(w, u);
    vec3 radial = u * a_unit.x + v * a_unit.y;
    float r = mix(i_radius.x, i_radius.y, a_unit.z);
    // a frustum's normal leans towards its thin end by the slope (ra - rb) / len
    v_normal = normalize(radial * len + w * (i_radius.x - i_radius.y));
    v_colour = i_colour;
    gl_Position = u_vp * vec4(i_a + w * (a_unit.z * len) + radial * r, 1.0);
}
"""
LIMB_FRAGMENT = _LIT_FRAGMENT

SPHERE_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_unit;     // a unit sphere: position == normal
layout(location = 1) in vec4 i_sphere;   // centre xyz, radius
layout(location = 2) in vec3 i_colour;
uniform mat4 u_vp;
out vec3 v_normal;
out vec3 v_colour;
void main() {
    v_normal = a_unit;
    v_colour = i_colour;
    gl_Position = u_vp * vec4(i_sphere.xyz + a_unit * i_sphere.w, 1.0);
}
"""
SPHERE_FRAGMENT = _LIT_FRAGMENT

FLOOR_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_tile;     // x, z, checker parity (0 or 1)
uniform mat4 u_vp;
uniform vec3 u_background;
uniform vec3 u_tile_a;
uniform vec3 u_tile_b;
uniform vec3 u_accent;
uniform float u_extent;        // the floor fades into the background by here
uniform vec2 u_centre;         // under the avatar
uniform float u_flash;         // 1 at a beat, decaying to 0
out vec3 v_colour;
void main() {
    vec2 xz = a_tile.xy;
    float d = length(xz - u_centre);
    vec3 c = mix(u_tile_a, u_tile_b, a_tile.z);
    c += u_accent * u_flash * 0.45 * exp(-d * d / 0.8);     // the floor glows on a beat
    v_colour = mix(c, u_background, smoothstep(0.3 * u_extent, u_extent, d));
    gl_Position = u_vp * vec4(xz.x, 0.0, xz.y, 1.0);
}
"""
FLOOR_FRAGMENT = """
#version 330 core
in vec3 v_colour;
out vec4 frag;
void main() {
    frag = vec4(v_colour, 1.0);
}
"""

RING_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_ring;     // cos, sin, side (-1 inner edge, +1 outer)
uniform mat4 u_vp;
uniform vec2 u_centre;
uniform float u_radius;
uniform float u_width;
out float v_side;
void main() {
    float r = u_radius + 0.5 * u_width * a_ring.z;
    v_side = a_ring.z;
    // a millimetre above the floor, so depth testing keeps it in front of the tiles
    gl_Position = u_vp * vec4(u_centre.x + r * a_ring.x, 0.001, u_centre.y + r * a_ring.y, 1.0);
}
"""
RING_FRAGMENT = """
#version 330 core
in float v_side;
uniform vec3 u_colour;
uniform float u_alpha;
out vec4 frag;
void main() {
    frag = vec4(u_colour, u_alpha * (1.0 - abs(v_side)));
}
"""

RIBBON_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_prev;
layout(location = 2) in vec3 a_next;
layout(location = 3) in float a_side;    // -1 or +1: which edge of the strip
layout(location = 4) in float a_alpha;
uniform mat4 u_vp;
uniform vec2 u_half_viewport;            // pixels per NDC unit
uniform float u_width;                   // pixels
out float v_alpha;
out float v_side;
void main() {
    vec4 c = u_vp * vec4(a_pos, 1.0);
    vec4 p = u_vp * vec4(a_prev, 1.0);
    vec4 n = u_vp * vec4(a_next, 1.0);
    vec2 sp = p.xy / max(p.w, 1e-6) * u_half_viewport;
    vec2 sn = n.xy / max(n.w, 1e-6) * u_half_viewport;
    vec2 d = sn - sp;
    d = length(d) > 1e-4 ? normalize(d) : vec2(1.0, 0.0);
    vec2 offset = vec2(-d.y, d.x) * a_side * 0.5 * u_width / u_half_viewport;
    gl_Position = vec4(c.xy + offset * c.w, c.z, c.w);
    v_alpha = a_alpha;
    v_side = a_side;
}
"""
RIBBON_FRAGMENT = """
#version 330 core
in float v_alpha;
in float v_side;
uniform vec3 u_colour;
out vec4 frag;
void main() {
    // soft edges stand in for antialiasing on a renderer without MSAA
    float edge = 1.0 - smoothstep(0.55, 1.0, abs(v_side));
    frag = vec4(u_colour, v_alpha * edge);
}
"""

# The avatar's own meshes, skinned on the GPU (linear blend skinning,
# live/body/skin.py): one mat4 per slot in a float texture, four texels a
# row, so the joint count is bounded by the texture height, not by the
# uniform space (64 mat4 in GL 3.3's minimum, and VRoid avatars have 200).
SKIN_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_colour;
layout(location = 4) in vec4 a_slots;    // four slot indices (exact in float32)
layout(location = 5) in vec4 a_weights;  // summing to 1
uniform mat4 u_vp;
uniform sampler2D u_joints;              // RGBA32F, width 4 (columns), one row per slot
out vec3 v_normal;
out vec2 v_uv;
out vec4 v_colour;
mat4 joint(float slot) {
    int row = int(slot + 0.5);
    return mat4(texelFetch(u_joints, ivec2(0, row), 0), texelFetch(u_joints, ivec2(1, row), 0),
                texelFetch(u_joints, ivec2(2, row), 0), texelFetch(u_joints, ivec2(3, row), 0));
}
void main() {
    mat4 skin = a_weights.x * joint(a_slots.x) + a_weights.y * joint(a_slots.y)
              + a_weights.z * joint(a_slots.z) + a_weights.w * joint(a_slots.w);
    v_normal = mat3(skin) * a_normal;
    v_uv = a_uv;
    v_colour = a_colour;
    gl_Position = u_vp * (skin * vec4(a_position, 1.0));
}
"""
# Base colour (factor x texture x vertex colour) under the view's light;
# MToon's toon ramp is approximated by a soft Lambert with a high floor, so
# the avatar reads like its VRM look rather than like a shiny PBR model.
SKIN_FRAGMENT = """
#version 330 core
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_colour;
uniform sampler2D u_texture;             // a 1x1 white one when the material has none
uniform vec4 u_base;
uniform vec3 u_emissive;
uniform vec3 u_light;
uniform float u_unlit;                   // 1: KHR_materials_unlit / unlit VRM shaders
uniform float u_cutoff;                  // alpha below this is discarded (MASK), else -1
uniform float u_opaque;                  // 1: OPAQUE and MASK write alpha 1
out vec4 frag;
void main() {
    vec4 c = u_base * v_colour * texture(u_texture, v_uv);
    if (c.a < u_cutoff) discard;
    vec3 n = length(v_normal) > 1e-6 ? normalize(v_normal) : vec3(0.0, 0.0, 1.0);
    if (!gl_FrontFacing) n = -n;         // double-sided cloth and hair, lit on both sides
    float hemi = 0.5 + 0.5 * n.y;
    float lambert = max(dot(n, u_light), 0.0);
    float shade = mix(0.45 + 0.15 * hemi + 0.40 * lambert, 1.0, u_unlit);
    frag = vec4(min(c.rgb * shade + u_emissive, vec3(1.0)), mix(c.a, 1.0, u_opaque));
}
"""

# The drawn eyes (live/view/geometry.py eye_instances): a unit sphere
# stretched along three half axes per instance, an ellipsoid.
EYE_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_unit;
layout(location = 1) in vec3 i_centre;
layout(location = 2) in vec3 i_right;
layout(location = 3) in vec3 i_up;
layout(location = 4) in vec3 i_forward;
layout(location = 5) in vec3 i_colour;
uniform mat4 u_vp;
out vec3 v_normal;
out vec3 v_colour;
void main() {
    // an ellipsoid's normal: each axis divided by its squared length
    v_normal = a_unit.x * i_right / max(dot(i_right, i_right), 1e-12)
             + a_unit.y * i_up / max(dot(i_up, i_up), 1e-12)
             + a_unit.z * i_forward / max(dot(i_forward, i_forward), 1e-12);
    v_colour = i_colour;
    gl_Position = u_vp * vec4(i_centre + a_unit.x * i_right + a_unit.y * i_up
                              + a_unit.z * i_forward, 1.0);
}
"""
EYE_FRAGMENT = _LIT_FRAGMENT
