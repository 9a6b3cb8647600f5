#version 450 core
// The sun's shadow map (runtime/gl/include/prt/sun_shadow.h): depth only, from prt.vert.
void main() {}
