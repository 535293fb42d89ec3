#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 2: per row, which anchored cubes are complete, which
// owned edges cross the surface, each cube's configuration and the row's
// triangles. One invocation walks one block's 64 rows, so the 7 neighbours
// on the + side are looked up once per block, not once per row, and rows
// read for one row are reused for the next.
#include "common/mesh_volume.glsl"

layout(local_size_x = 8) in;

// Row (y, z) of block `here` as 9-bit masks, bit 8 from the same row of
// block `next` (the +x neighbour).
void row9(uint here, uint next, uint row, out uint observed, out uint inside) {
  uint h = load_occupancy(here * 64u + row);
  uint n = load_occupancy(next * 64u + row);
  observed = (h & 0xFFu) | ((n & 1u) << 8);
  inside = ((h >> 8) & 0xFFu) | (((n >> 8) & 1u) << 8);
}

uint cube_config(uint x, uint i00, uint i10, uint i01, uint i11) {
  // Corner c = (dx, dy, dz) sits in row (dy, dz) at bit x + dx.
  return ((i00 >> x) & 3u) | (((i10 >> x) & 3u) << 2) | (((i01 >> x) & 3u) << 4) | (((i11 >> x) & 3u) << 6);
}

void main() {
  uint item = flat_invocation_index();
  if (item >= pc.block_count) return;
  uint b = pc.first_block + item;
  uint px = neighbor_of(b, ivec3(1, 0, 0)), py = neighbor_of(b, ivec3(0, 1, 0));
  uint pxy = neighbor_of(b, ivec3(1, 1, 0)), pz = neighbor_of(b, ivec3(0, 0, 1));
  uint pxz = neighbor_of(b, ivec3(1, 0, 1)), pyz = neighbor_of(b, ivec3(0, 1, 1));
  uint pxyz = neighbor_of(b, ivec3(1, 1, 1));
  for (uint z = 0u; z < 8u; ++z) {
    bool top_z = z == 7u;
    // Blocks holding layer z + 1 (here and along +x, then along +y).
    uint bz = top_z ? pz : b, bzx = top_z ? pxz : px, bzy = top_z ? pyz : py, bzxy = top_z ? pxyz : pxy;
    uint z1 = (z + 1u) & 7u;
    // Rows (y, z) and (y, z + 1) carry over from the previous y's rows
    // (y + 1, ...), so each step loads two rows, not four.
    uint o00, i00, o01, i01;
    row9(b, px, 8u * z, o00, i00);
    row9(bz, bzx, 8u * z1, o01, i01);
    for (uint y = 0u; y < 8u; ++y) {
      bool top_y = y == 7u;
      uint y1 = (y + 1u) & 7u;
      uint o10, i10, o11, i11;
      row9(top_y ? py : b, top_y ? pxy : px, y1 + 8u * z, o10, i10);
      row9(top_y ? bzy : bz, top_y ? bzxy : bzx, y1 + 8u * z1, o11, i11);
      uint complete = o00 & (o00 >> 1) & o10 & (o10 >> 1) & o01 & (o01 >> 1) & o11 & (o11 >> 1) & 0xFFu;
      uint cross_x = o00 & (o00 >> 1) & (i00 ^ (i00 >> 1)) & 0xFFu;
      uint cross_y = o00 & o10 & (i00 ^ i10) & 0xFFu;
      uint cross_z = o00 & o01 & (i00 ^ i01) & 0xFFu;
      // A complete cube has triangles iff some corner is inside and some not.
      uint any_in = i00 | (i00 >> 1) | i10 | (i10 >> 1) | i01 | (i01 >> 1) | i11 | (i11 >> 1);
      uint all_in = i00 & (i00 >> 1) & i10 & (i10 >> 1) & i01 & (i01 >> 1) & i11 & (i11 >> 1);
      uint meshed = complete & any_in & ~all_in & 0xFFu;
      uint lo = 0u, hi = 0u, triangles = 0u;
      for (uint x = 0u; x < 4u; ++x) {
        uint c_lo = cube_config(x, i00, i10, i01, i11), c_hi = cube_config(x + 4u, i00, i10, i01, i11);
        lo |= c_lo << (8u * x);
        hi |= c_hi << (8u * x);
        triangles += ((meshed >> x) & 1u) * uint(mc_entry(c_lo, 0u)) +
                     ((meshed >> (x + 4u)) & 1u) * uint(mc_entry(c_hi, 0u));
      }
      store_cube_mask(b * 64u + y + 8u * z,
                      uvec2(complete | (cross_x << 8) | (cross_y << 16) | (cross_z << 24), triangles | (meshed << 8)));
      store_cube_config(b * 64u + y + 8u * z, uvec2(lo, hi));
      o00 = o10;
      i00 = i10;
      o01 = o11;
      i01 = i11;
    }
  }
}
