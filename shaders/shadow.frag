#version 330 core
// A shadow map keeps depth only; the pass draws with a slope-scaled depth offset.
void main() {
}
