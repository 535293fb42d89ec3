// The block pool's voxels (engine/map/block_pool.h): 8x8x8 voxels per block,
// blocks in pages reached through a table of buffer device addresses, since
// the pool outgrows one binding (128 MiB on lavapipe) and lavapipe cannot
// index descriptor arrays non-uniformly.
//
// Before including, define VOXEL_PAGE_TABLE_BINDING. The pipeline sets
// specialization constant 0 to the blocks per page.

#ifndef VOXEL_POOL_GLSL
#define VOXEL_POOL_GLSL

const uint BLOCK_SIDE = 8u;
const uint BLOCK_VOXELS = 512u;

layout(constant_id = 0) const uint BLOCKS_PER_PAGE = 4096u;

struct Voxel {
  float tsdf;    // signed distance / truncation, in [-1, 1]
  float weight;  // 0: never observed
  uint rgba;     // running-average colour, RGBA8 (alpha unused)
};

layout(buffer_reference, std430, buffer_reference_align = 4) buffer VoxelPage {
  Voxel voxels[];
};

layout(std430, set = 0, binding = VOXEL_PAGE_TABLE_BINDING) readonly buffer VoxelPageTable {
  uint64_t voxel_pages[];
};

VoxelPage voxel_page(uint slot) { return VoxelPage(voxel_pages[slot / BLOCKS_PER_PAGE]); }

uint voxel_index_in_page(uint slot, uint local) {
  return (slot % BLOCKS_PER_PAGE) * BLOCK_VOXELS + local;
}

uint local_voxel_index(uvec3 v) { return v.x + BLOCK_SIDE * (v.y + BLOCK_SIDE * v.z); }

#endif  // VOXEL_POOL_GLSL
