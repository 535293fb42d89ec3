#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Marching cubes, step 3: per row, which crossing edges carry a vertex (a
// vertex no triangle uses is never made: the edge must lie on a complete
// cube), the row's vertex count, and the vertices and triangles of the rows
// before it; per block, the totals the host scans over blocks. One
// invocation walks one block's 64 rows in order, so the prefix sums stay in
// registers, the 6 neighbours on the - side are looked up once, and rows
// read for one row are reused for the next.
#include "common/mesh_volume.glsl"

layout(local_size_x = 8) in;

uint complete_in(uint block, uint row) { return load_cube_mask(block * 64u + row).x & 0xFFu; }

void main() {
  uint item = flat_invocation_index();
  if (item >= pc.block_count) return;
  uint b = pc.first_block + item;
  uint mx = neighbor_of(b, ivec3(-1, 0, 0)), my = neighbor_of(b, ivec3(0, -1, 0));
  uint mz = neighbor_of(b, ivec3(0, 0, -1)), mxy = neighbor_of(b, ivec3(-1, -1, 0));
  uint mxz = neighbor_of(b, ivec3(-1, 0, -1)), myz = neighbor_of(b, ivec3(0, -1, -1));
  uint vertices = 0u, triangles = 0u;
  for (uint z = 0u; z < 8u; ++z) {
    bool low_z = z == 0u;
    uint z0 = (z - 1u) & 7u;
    // Blocks holding layer z - 1 (here and along -x), and the rows of y - 1
    // (from the -y blocks at y = 0, then carried over from the previous y).
    uint bz = low_z ? mz : b, bzx = low_z ? mxz : mx;
    uint c10 = complete_in(my, 7u + 8u * z), c11 = complete_in(low_z ? myz : my, 7u + 8u * z0);
    uint l10 = complete_in(mxy, 7u + 8u * z) >> 7;
    for (uint y = 0u; y < 8u; ++y) {
      uint r = y + 8u * z;
      uvec2 own = load_cube_mask(b * 64u + r);
      // Complete cubes anchored at rows (y - dy, z - dz), here and in the
      // -x block (whose bit 7 is the cube left of x = 0).
      uint c00 = own.x & 0xFFu;
      uint c01 = complete_in(bz, y + 8u * z0);
      uint l00 = complete_in(mx, r) >> 7;
      uint l01 = complete_in(bzx, y + 8u * z0) >> 7;
      // Cubes sharing an x-edge: anchored at (x, y - dy, z - dz); a y-edge:
      // (x - dx, y, z - dz); a z-edge: (x - dx, y - dy, z).
      uint near_x = c00 | c10 | c01 | c11;
      uint near_y = (c00 | (c00 << 1) | l00 | c01 | (c01 << 1) | l01) & 0xFFu;
      uint near_z = (c00 | (c00 << 1) | l00 | c10 | (c10 << 1) | l10) & 0xFFu;
      uint vx = (own.x >> 8) & 0xFFu & near_x;
      uint vy = (own.x >> 16) & 0xFFu & near_y;
      uint vz = (own.x >> 24) & 0xFFu & near_z;
      uint count = bitCount(vx) + bitCount(vy) + bitCount(vz);
      store_vertex_row(b * 64u + r, uvec2(vx | (vy << 8) | (vz << 16) | (count << 24), vertices | (triangles << 16)));
      vertices += count;
      triangles += own.y & 0xFFu;
      c10 = c00;
      c11 = c01;
      l10 = l00;
    }
  }
  block_totals[b] = uvec2(vertices, triangles);
}
