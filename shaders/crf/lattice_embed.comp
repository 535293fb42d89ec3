#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Lattice build, step 1, one invocation per point: elevate the feature onto
// the lattice's hyperplane, find the enclosing simplex and its barycentric
// weights (Adams et al. 2010, as densecrf computes them), insert the d + 1
// simplex vertices into the hash. The invocation whose compare-and-swap
// creates an entry numbers it (a dense lattice index) and records its key.
// Writes the hash entries (resolved to lattice indices by lattice_resolve),
// the weights and the point's self response (the lattice's k~(i, i)).

#define LATTICE_PARAMS_BINDING 0
#define LATTICE_KEYS_BINDING 1
#define LATTICE_VALUES_BINDING 2
#include "crf/lattice.glsl"

layout(constant_id = 1) const bool GROUPED = false;
layout(local_size_x = 64) in;

layout(set = 0, binding = 3) uniform samplerBuffer features;  // R32_SFLOAT, N x DIMS (a texel fetch is faster on lavapipe)
layout(std430, binding = 4) readonly buffer Groups { uint groups[]; };
layout(std430, binding = 5) writeonly buffer SliceIndex0 { uvec4 slice_index0[]; };
layout(std430, binding = 6) writeonly buffer SliceIndex1 { uvec4 slice_index1[]; };
layout(std430, binding = 7) writeonly buffer SliceWeight0 { vec4 slice_weight0[]; };
layout(std430, binding = 8) writeonly buffer SliceWeight1 { vec4 slice_weight1[]; };
layout(std430, binding = 9) writeonly buffer SelfWeight { float self_weight[]; };
layout(std430, binding = 10) writeonly buffer LatticeKeys { uint64_t lattice_keys[]; };
// [0] lattice points numbered, [1] failed inserts (table full or a key
// outside its field: the host rebuilds bigger)
layout(std430, binding = 11) buffer Counters { uint counters[]; };

layout(push_constant) uniform Push { float gain; } pc;

uint lattice_insert(uint64_t key) {
  uint mask = lattice.info.y - 1u;
  uint e = lattice_hash(key) & mask;
  for (uint i = 0u; i < LATTICE_MAX_PROBES; ++i) {
    uint64_t k = load_hash_key(e);
    if (k == key) return e;
    if (k == LATTICE_EMPTY_KEY) {
      uint64_t previous = atomicCompSwap(hash_keys[e], LATTICE_EMPTY_KEY, key);
      if (previous == LATTICE_EMPTY_KEY) {
        uint dense = atomicAdd(counters[0], 1u);
        if (dense < lattice.info.z) lattice_keys[dense] = key;
        hash_values[e] = dense;
        return e;
      }
      if (previous == key) return e;
    }
    e = (e + 1u) & mask;
  }
  return LATTICE_NONE;
}

void main() {
  uint p = flat_invocation_index();
  if (p >= lattice.info.x) return;
  const int d = int(DIMS);
  float elevated[8];
  int rem0[8];
  int rank[8];
  float bary[9];
  precise float sm = 0.0;
  for (int j = d; j > 0; --j) {
    precise float cf = texelFetch(features, int(p * DIMS) + j - 1).x * lattice.scale[(j - 1) >> 2][(j - 1) & 3];
    precise float e = sm - float(j) * cf;
    elevated[j] = e;
    sm += cf;
  }
  elevated[0] = sm;
  int sum = 0;
  for (int i = 0; i <= d; ++i) {
    precise float v = elevated[i] / float(d + 1);
    int up = int(ceil(v)) * (d + 1);
    int down = int(floor(v)) * (d + 1);
    precise float du = float(up) - elevated[i];
    precise float dd = elevated[i] - float(down);
    rem0[i] = du < dd ? up : down;
    sum += rem0[i];
    rank[i] = 0;
  }
  sum /= d + 1;
  for (int i = 0; i < d; ++i) {
    precise float di = elevated[i] - float(rem0[i]);
    for (int j = i + 1; j <= d; ++j) {
      precise float dj = elevated[j] - float(rem0[j]);
      if (di < dj) {
        rank[i]++;
      } else {
        rank[j]++;
      }
    }
  }
  for (int i = 0; i <= d; ++i) {
    rank[i] += sum;
    if (rank[i] < 0) {
      rank[i] += d + 1;
      rem0[i] += d + 1;
    } else if (rank[i] > d) {
      rank[i] -= d + 1;
      rem0[i] -= d + 1;
    }
  }
  for (int i = 0; i <= d + 1; ++i) bary[i] = 0.0;
  for (int i = 0; i <= d; ++i) {
    precise float v = (elevated[i] - float(rem0[i])) / float(d + 1);
    bary[d - rank[i]] += v;
    bary[d - rank[i] + 1] -= v;
  }
  bary[0] += 1.0 + bary[d + 1];

  uint64_t group_bits = GROUPED ? group_field(groups[p]) : 0ul;
  uint entry[8];
  bool failed = false;
  for (int r = 0; r < 8; ++r) entry[r] = LATTICE_NONE;
  for (int r = 0; r <= d; ++r) {
    uint64_t key = group_bits;
    bool fits = true;
    for (int i = 0; i < d; ++i) {
      int c = rem0[i] + (rank[i] <= d - r ? r : r - (d + 1));
      fits = fits && coord_fits(c, uint(i));
      key |= fits ? coord_field(c, uint(i)) : 0ul;
    }
    entry[r] = fits ? lattice_insert(key) : LATTICE_NONE;
    failed = failed || entry[r] == LATTICE_NONE;
  }
  if (failed) atomicAdd(counters[1], 1u);

  // k~(i, i): the blur's response between simplex vertices r and r' is
  // 2^-k + 2^-(d+1-k) for k = |r - r'| > 0 and 1 + 2^-d for k = 0.
  float self_response = 0.0;
  for (int r = 0; r <= d; ++r) {
    for (int s = 0; s <= d; ++s) {
      int k = abs(r - s);
      float b = k == 0 ? 1.0 + exp2(-float(d)) : exp2(-float(k)) + exp2(-float(d + 1 - k));
      self_response += bary[r] * bary[s] * b;
    }
  }
  slice_index0[p] = uvec4(entry[0], entry[1], entry[2], entry[3]);
  slice_weight0[p] = vec4(bary[0], bary[1], bary[2], bary[3]) * vec4(lessThan(ivec4(0, 1, 2, 3), ivec4(d + 1)));
  if (DIMS >= 4u) {
    slice_index1[p] = uvec4(entry[4], entry[5], entry[6], entry[7]);
    slice_weight1[p] = vec4(bary[4], bary[5], bary[6], bary[7]) * vec4(lessThan(ivec4(4, 5, 6, 7), ivec4(d + 1)));
  }
  self_weight[p] = self_response * pc.gain;
}
