// The material of the object being drawn (see renderer/material.py).
uniform vec3 material_ambient;
uniform vec3 material_diffuse;
uniform vec3 material_specular;
uniform vec3 material_emission;
uniform float material_shininess;
uniform bool use_vertex_color;   // per-vertex colours replace the diffuse colour
