// An equirectangular environment (renderer/scene/environment.py): the image's
// centre is the view down -z, its right half +x, its top +y.
uniform float environment_intensity;

vec2 equirectangular(vec3 d) {
    const float pi = 3.14159265358979;
    return vec2(0.5 + atan(d.x, -d.z) / (2.0 * pi), 0.5 + asin(clamp(d.y, -1.0, 1.0)) / pi);
}
