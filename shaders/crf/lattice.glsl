// The permutohedral lattice's shared parts (engine/crf/gpu_lattice.h): the
// per-lattice constants, packing of lattice keys into 64 bits, and the GPU
// hash from keys to lattice points. The hash is the engine's scheme
// (common/block_hash.glsl): open addressing, linear probing, insertion by a
// compare-and-swap on the key itself, every probe loop bounded, so nothing
// spins on lavapipe.
//
// A lattice point is d integer coordinates (the (d+1)-th is minus their
// sum) and, for grouped lattices, a group: coordinate i is stored as
// (c_i - key_min[i]) << key_shift[i], the group above the coordinates. The
// host sizes the fields from the features' bounding box (gpu_lattice.cpp).
//
// Before including, define LATTICE_PARAMS_BINDING and, for the hash,
// LATTICE_KEYS_BINDING and LATTICE_VALUES_BINDING.

#ifndef CRF_LATTICE_GLSL
#define CRF_LATTICE_GLSL

layout(constant_id = 0) const uint DIMS = 3u;

layout(std140, set = 0, binding = LATTICE_PARAMS_BINDING) uniform LatticeParams {
  uvec4 info;        // x: points, y: hash capacity (power of two), z: max lattice points, w: group shift
  vec4 scale[2];     // elevation scale per feature coordinate
  ivec4 key_min[2];  // smallest value of each key coordinate
  uvec4 key_shift[2];
  uvec4 key_bits[2];
} lattice;

const uint64_t LATTICE_EMPTY_KEY = 0xFFFFFFFFFFFFFFFFul;
const uint LATTICE_NONE = 0xFFFFFFFFu;
const uint LATTICE_MAX_PROBES = 64u;

// Unpacked coordinate i of a key, and whether c fits field i.
int key_coord(uint64_t key, uint i) {
  uint bits = lattice.key_bits[i >> 2][i & 3u];
  uint64_t mask = (1ul << bits) - 1ul;
  return int(uint((key >> lattice.key_shift[i >> 2][i & 3u]) & mask)) + lattice.key_min[i >> 2][i & 3u];
}
bool coord_fits(int c, uint i) {
  int rel = c - lattice.key_min[i >> 2][i & 3u];
  return rel >= 0 && uint(rel) < (1u << lattice.key_bits[i >> 2][i & 3u]);
}
uint64_t coord_field(int c, uint i) {
  return uint64_t(uint(c - lattice.key_min[i >> 2][i & 3u])) << lattice.key_shift[i >> 2][i & 3u];
}
uint64_t group_field(uint g) { return uint64_t(g) << lattice.info.w; }
uint key_group(uint64_t key) { return uint(key >> lattice.info.w) & 0xFFu; }
uint64_t with_group(uint64_t key, uint g) {
  return (key & ((1ul << lattice.info.w) - 1ul)) | group_field(g);
}

uint lattice_hash(uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdul;
  k ^= k >> 33;
  k *= 0xc4ceb9fe1a85ec53ul;
  k ^= k >> 33;
  return uint(k);
}

#ifdef LATTICE_KEYS_BINDING
#ifdef LATTICE_HASH_TEXELS
// A pass that only reads the finished hash fetches it as texels (keys as
// R32G32_UINT pairs, values as R32_UINT): faster on lavapipe.
layout(set = 0, binding = LATTICE_KEYS_BINDING) uniform usamplerBuffer hash_key_texels;
layout(set = 0, binding = LATTICE_VALUES_BINDING) uniform usamplerBuffer hash_value_texels;

uint64_t load_hash_key(uint e) { return packUint2x32(texelFetch(hash_key_texels, int(e)).xy); }
uint hash_value(uint e) { return texelFetch(hash_value_texels, int(e)).x; }
#else
layout(std430, set = 0, binding = LATTICE_KEYS_BINDING) buffer LatticeHashKeys { uint64_t hash_keys[]; };
layout(std430, set = 0, binding = LATTICE_VALUES_BINDING) buffer LatticeHashValues { uint hash_values[]; };

uint64_t load_hash_key(uint e) {
  return atomicLoad(hash_keys[e], gl_ScopeDevice, gl_StorageSemanticsBuffer, gl_SemanticsRelaxed);
}
uint hash_value(uint e) { return hash_values[e]; }
#endif

// Hash entry holding `key`, or LATTICE_NONE.
uint lattice_find(uint64_t key) {
  uint mask = lattice.info.y - 1u;
  uint e = lattice_hash(key) & mask;
  for (uint i = 0u; i < LATTICE_MAX_PROBES; ++i) {
    uint64_t k = load_hash_key(e);
    if (k == key) return e;
    if (k == LATTICE_EMPTY_KEY) return LATTICE_NONE;
    e = (e + 1u) & mask;
  }
  return LATTICE_NONE;
}
#endif

#endif  // CRF_LATTICE_GLSL
