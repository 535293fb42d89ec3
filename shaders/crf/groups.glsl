// Up to four channel groups (vec4 of class channels each) per dispatch: one
// binding per group, named with constant indices and cut at GROUPS by a
// specialisation constant, since lavapipe runs every case of a dynamic
// choice of buffer (docs/lavapipe.md).
//
// DECLARE_GROUPS(Name, array, first_binding, qualifier) declares
// `array0 .. array3` at four consecutive bindings.

#ifndef CRF_GROUPS_GLSL
#define CRF_GROUPS_GLSL

layout(constant_id = 1) const uint GROUPS = 1u;

#define DECLARE_GROUPS(Name, array, first, qualifier)                                        \
  layout(std430, binding = first) qualifier buffer Name##0 { vec4 array##0[]; };             \
  layout(std430, binding = first + 1) qualifier buffer Name##1 { vec4 array##1[]; };         \
  layout(std430, binding = first + 2) qualifier buffer Name##2 { vec4 array##2[]; };         \
  layout(std430, binding = first + 3) qualifier buffer Name##3 { vec4 array##3[]; };

#endif
