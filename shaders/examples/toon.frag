#version 330 core
// A toon (cel) shader: the diffuse term of our lighting equation quantized into
// `bands` steps, a hard specular highlight, and a dark rim where the surface turns
// away from the eye. Used as Material(shader=Program.from_files(fragment=...)): the
// vertex stage is ours (mesh.vert), which hands on v_position and v_normal in eye
// space; the material and the lights come from our include files.
#include "surface_in.glsl"
#include "lighting.glsl"

uniform float bands;         // how many tones (set from Python: program["bands"] = 4)
uniform vec3 rim_color;

out vec4 frag_color;

void main() {
    vec3 n = normalize(v_normal);
    vec3 d, s;
    light_sums(v_position, n, material_diffuse, material_specular, material_shininess, material_roughness, d, s);
    // Quantize the diffuse sum by its brightness, keeping its hue.
    float level = max(max(d.r, d.g), d.b);
    float stepped = floor(level * bands + 0.5) / bands;
    vec3 diffuse = level > 0.0 ? d * (stepped / level) : vec3(0.0);
    vec3 specular = step(0.5, max(max(s.r, s.g), s.b)) * material_specular;
    vec3 color = material_ambient + material_emission + diffuse + specular;
    float facing = abs(dot(n, normalize(-v_position)));
    color = mix(rim_color, color, smoothstep(0.2, 0.35, facing));
    frag_color = vec4(with_edges(color), 1.0);
}
