// The GPU hash table from block coordinates to block-pool slots
// (engine/map/sparse_volume.h; the host mirrors are in engine/map/
// map_types.h). Open addressing with linear probing; keys are inserted
// with a compare-and-swap on the key itself, so there are no locks to spin
// on: two invocations inserting the same key both end up at the same entry,
// and every probe loop is bounded (lavapipe cuts loops off).
//
// Before including, define BLOCK_HASH_BINDING (and BLOCK_HASH_READONLY for
// read-only users). The table capacity is a power of two.

#ifndef BLOCK_HASH_GLSL
#define BLOCK_HASH_GLSL

const uint64_t HASH_EMPTY_KEY = 0xFFFFFFFFFFFFFFFFul;
const uint64_t HASH_TOMBSTONE_KEY = 0xFFFFFFFFFFFFFFFEul;
const uint SLOT_UNASSIGNED = 0xFFFFFFFFu;
const uint HASH_MAX_PROBES = 64u;
// Block coordinates must lie in [-2^20, 2^20): 21 bits per axis.
const int BLOCK_COORD_LIMIT = 1048576;

struct HashEntry {
  uint64_t key;  // packed block coordinate, HASH_EMPTY_KEY or HASH_TOMBSTONE_KEY
  uint slot;     // block-pool slot, SLOT_UNASSIGNED until assigned
  uint stamp;    // id of the last allocation pass that touched the entry
};

layout(std430, set = 0, binding = BLOCK_HASH_BINDING) buffer BlockHashTable {
  HashEntry hash_entries[];
};

bool block_coord_in_range(ivec3 c) {
  return all(greaterThanEqual(c, ivec3(-BLOCK_COORD_LIMIT))) &&
         all(lessThan(c, ivec3(BLOCK_COORD_LIMIT)));
}

uint64_t pack_block_key(ivec3 c) {
  uvec3 u = uvec3(c + ivec3(BLOCK_COORD_LIMIT));  // 0 .. 2^21-1
  return (uint64_t(u.z) << 42) | (uint64_t(u.y) << 21) | uint64_t(u.x);
}

ivec3 unpack_block_key(uint64_t key) {
  uvec3 u = uvec3(uint(key & 0x1FFFFFul), uint((key >> 21) & 0x1FFFFFul), uint((key >> 42) & 0x1FFFFFul));
  return ivec3(u) - ivec3(BLOCK_COORD_LIMIT);
}

bool is_block_key(uint64_t key) { return (key >> 63) == 0ul; }

uint block_hash(ivec3 c) {
  // A linear combination is one-to-one on any box of blocks a scan spans
  // (the classic XOR of the same products is not: it collides heavily on
  // small coordinates), and the avalanche spreads neighbours over the table.
  uint h = uint(c.x) * 73856093u + uint(c.y) * 19349669u + uint(c.z) * 83492791u;
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

uint64_t load_key(uint e) {
  return atomicLoad(hash_entries[e].key, gl_ScopeDevice, gl_StorageSemanticsBuffer, gl_SemanticsRelaxed);
}

// Entry index holding `c`, or -1 when absent.
int hash_find(ivec3 c, uint capacity) {
  uint64_t key = pack_block_key(c);
  uint mask = capacity - 1u;
  uint e = block_hash(c) & mask;
  for (uint i = 0u; i < HASH_MAX_PROBES; ++i) {
    uint64_t k = load_key(e);
    if (k == key) return int(e);
    if (k == HASH_EMPTY_KEY) return -1;
    e = (e + 1u) & mask;
  }
  return -1;
}

#ifndef BLOCK_HASH_READONLY
// Finds or inserts `c`. Returns the entry index, or -1 when HASH_MAX_PROBES
// entries were probed without finding the key or a free entry (the table is
// too full: the host grows it and repeats the pass). `inserted` tells whether
// this invocation created the entry. Tombstones are never reused, so an
// insert can race only with other inserts, never with an erase.
int hash_insert(ivec3 c, uint capacity, out bool inserted) {
  inserted = false;
  uint64_t key = pack_block_key(c);
  uint mask = capacity - 1u;
  uint e = block_hash(c) & mask;
  for (uint i = 0u; i < HASH_MAX_PROBES; ++i) {
    uint64_t k = load_key(e);
    if (k == key) return int(e);
    if (k == HASH_EMPTY_KEY) {
      uint64_t previous = atomicCompSwap(hash_entries[e].key, HASH_EMPTY_KEY, key);
      if (previous == HASH_EMPTY_KEY) {
        inserted = true;
        return int(e);
      }
      if (previous == key) return int(e);
    }
    e = (e + 1u) & mask;
  }
  return -1;
}

// Replaces the key at entry `e` by a tombstone (run in its own pass).
void hash_erase_entry(uint e) {
  atomicExchange(hash_entries[e].key, HASH_TOMBSTONE_KEY);
  hash_entries[e].slot = SLOT_UNASSIGNED;
}
#endif

#endif  // BLOCK_HASH_GLSL
