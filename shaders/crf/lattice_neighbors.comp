#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Lattice build, step 4, one invocation per lattice point and one dispatch
// per direction j = 0 .. d: the lattice indices of the point's two
// neighbours along j (x -/+ ((d + 1) e_j - 1)), LATTICE_NONE where absent.
// The blur reads them every iteration; the hash is not probed again.
//
// Only the + neighbour is looked up: y = x + step exactly when x = y - step,
// so the point that finds y also writes itself as y's - neighbour (the
// only writer of that word). Half the hash probes, most of them for absent
// neighbours; the buffer starts filled with LATTICE_NONE.

#define LATTICE_PARAMS_BINDING 0
#define LATTICE_KEYS_BINDING 1
#define LATTICE_VALUES_BINDING 2
#define LATTICE_HASH_TEXELS
#include "crf/lattice.glsl"

layout(local_size_x = 64) in;

layout(set = 0, binding = 3) uniform usamplerBuffer lattice_keys;  // R32G32_UINT
layout(std430, binding = 4) writeonly buffer Neighbors { uint neighbors[]; };  // per point: -, + neighbour

layout(push_constant) uniform Push {
  uint lattice_points;
  uint direction;
} pc;

uint neighbor(uint64_t key, int step) {
  uint64_t n = with_group(0ul, key_group(key));
  bool fits = true;
  const int d = int(DIMS);
  for (int i = 0; i < d; ++i) {
    int c = key_coord(key, uint(i)) + (uint(i) == pc.direction ? -d * step : step);
    fits = fits && coord_fits(c, uint(i));
    n |= fits ? coord_field(c, uint(i)) : 0ul;
  }
  uint e = fits ? lattice_find(n) : LATTICE_NONE;
  return e == LATTICE_NONE ? LATTICE_NONE : hash_value(e);
}

void main() {
  uint l = flat_invocation_index();
  if (l >= pc.lattice_points) return;
  uint64_t key = packUint2x32(texelFetch(lattice_keys, int(l)).xy);
  uint up = neighbor(key, 1);
  neighbors[2u * l + 1u] = up;
  if (up != LATTICE_NONE) neighbors[2u * up] = l;
}
