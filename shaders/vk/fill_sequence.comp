#version 460
#extension GL_GOOGLE_include_directive : require
// Writes out[i] = (a * i / b) * a + c with plain mul/div/add (no fused multiply-add); a smoke test
// of the compute path and of lavapipe's float rounding.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) buffer Out { float values[]; };
layout(push_constant) uniform Push { float a; float b; float c; uint n; } pc;
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.n) return;
  precise float x = pc.a * float(i);
  precise float y = x / pc.b;
  precise float z = y * pc.a + pc.c;
  values[i] = z;
}
