#include "engine/mesh/marching_cubes.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <tuple>

#include "engine/mesh/mc_table.h"
#include "engine/vk/context.h"
#include "engine/vk/paged_array.h"

namespace semfuse::engine {
namespace {

constexpr uint32_t kNoBlock = 0xFFFFFFFFu;
constexpr uint32_t kScratchBytesPerBlock = 2 * kBlockVoxels * sizeof(uint16_t);

struct MeshBlock {
  int32_t x, y, z;
  uint32_t slot;
};
struct LinkPush {
  uint32_t block_count;
  uint32_t table_capacity;
};
struct CountPush {
  uint32_t block_count;
};
struct EmitPush {
  uint32_t first_block;
  uint32_t block_count;
  uint32_t vertex_base;
  uint32_t triangle_base;
  float voxel_size;
};

void append_stages(std::vector<vk::StageTime>& into, const std::vector<vk::StageTime>& from) {
  for (const auto& s : from) {
    auto it = std::find_if(into.begin(), into.end(), [&](const vk::StageTime& t) { return t.stage == s.stage; });
    if (it == into.end()) {
      into.push_back(s);
    } else {
      it->milliseconds += s.milliseconds;
    }
  }
}

// One emit chunk: blocks [first, first + count) and where their output starts.
struct Chunk {
  uint32_t first = 0, count = 0;
  uint64_t vertex_base = 0, triangle_base = 0;
  uint64_t vertices = 0, triangles = 0;
};

}  // namespace

MarchingCubes::MarchingCubes(vk::Context& context, const SparseVolume& volume, uint64_t max_chunk_bytes)
    : context_(context), volume_(volume), max_chunk_bytes_(max_chunk_bytes) {
  const uint64_t page_limit = std::min(context.limits().max_buffer_size, context.limits().max_storage_buffer_range);
  scratch_blocks_per_page_ = static_cast<uint32_t>(std::min<uint64_t>(65536, page_limit / kScratchBytesPerBlock));
  const std::vector<vk::SpecializationConstant> spec = {{0, volume.blocks_per_page()},
                                                        {1, scratch_blocks_per_page_}};
  link_ = vk::ComputePipeline(context, {"mesh/link_neighbors", 4, sizeof(LinkPush), spec});
  classify_ = vk::ComputePipeline(context, {"mesh/classify", 4, sizeof(CountPush), spec});
  count_ = vk::ComputePipeline(context, {"mesh/count", 6, sizeof(CountPush), spec});
  emit_ = vk::ComputePipeline(context, {"mesh/emit", 10, sizeof(EmitPush), spec});
  const std::vector<int32_t> table = mc_table_for_gpu();
  static_assert(kMcGpuRowWidth == 16, "the mesh shaders index the case table in rows of 16");
  mc_table_ = vk::Buffer(context, table.size() * sizeof(int32_t), vk::MemoryUse::Device, "marching cubes table");
  vk::upload(context, mc_table_, table.data(), table.size() * sizeof(int32_t));
}

TriangleMesh MarchingCubes::extract(MeshExtractionStats* stats_out) {
  const auto start = std::chrono::steady_clock::now();
  MeshExtractionStats stats;
  TriangleMesh mesh;

  // The blocks in mesh order.
  std::vector<std::pair<BlockCoord, uint32_t>> blocks = volume_.download_block_slots();
  std::sort(blocks.begin(), blocks.end(), [](const auto& a, const auto& b) {
    return std::tie(a.first.z, a.first.y, a.first.x) < std::tie(b.first.z, b.first.y, b.first.x);
  });
  const uint32_t n = static_cast<uint32_t>(blocks.size());
  stats.blocks = n;
  if (n == 0) {
    if (stats_out) *stats_out = stats;
    return mesh;
  }
  if (uint64_t(n) * 27 * sizeof(uint32_t) > context_.limits().max_storage_buffer_range) {
    throw std::runtime_error("meshing " + std::to_string(n) + " blocks exceeds one neighbour-table binding");
  }

  std::vector<MeshBlock> list(n);
  std::vector<uint32_t> mesh_index_of_slot(volume_.block_capacity(), kNoBlock);
  for (uint32_t i = 0; i < n; ++i) {
    list[i] = {blocks[i].first.x, blocks[i].first.y, blocks[i].first.z, blocks[i].second};
    mesh_index_of_slot[blocks[i].second] = i;
  }
  vk::Buffer mesh_blocks(context_, n * sizeof(MeshBlock), vk::MemoryUse::Device, "mesh blocks");
  vk::upload(context_, mesh_blocks, list.data(), n * sizeof(MeshBlock));
  vk::Buffer slot_to_mesh(context_, mesh_index_of_slot.size() * sizeof(uint32_t), vk::MemoryUse::Device,
                          "mesh index of slot");
  vk::upload(context_, slot_to_mesh, mesh_index_of_slot.data(), mesh_index_of_slot.size() * sizeof(uint32_t));
  vk::Buffer neighbors(context_, uint64_t(n) * 27 * sizeof(uint32_t), vk::MemoryUse::Device, "block neighbours");
  vk::PagedArray scratch(context_, "mesh scratch", kScratchBytesPerBlock, scratch_blocks_per_page_,
                         (n + scratch_blocks_per_page_ - 1) / scratch_blocks_per_page_);
  scratch.reserve(n);
  vk::Buffer counts(context_, n * sizeof(uint32_t) * 2, vk::MemoryUse::Readback, "block mesh counts");

  const auto& voxel_table = volume_.voxel_pages().page_table();
  vk::CommandRecorder rec(context_);
  rec.begin();
  rec.mark("mesh link");
  rec.dispatch(link_, {volume_.hash_table().whole(), mesh_blocks.whole(), slot_to_mesh.whole(), neighbors.whole()},
               LinkPush{n, volume_.hash_capacity()}, vk::grid_for(context_, uint64_t(n) * 27, 64));
  rec.barrier();
  rec.mark("mesh classify");
  rec.dispatch(classify_, {voxel_table.whole(), mesh_blocks.whole(), neighbors.whole(), scratch.page_table().whole()},
               CountPush{n}, vk::grid_for(context_, n, 1));
  rec.barrier();
  rec.mark("mesh count");
  rec.dispatch(count_,
               {voxel_table.whole(), mesh_blocks.whole(), neighbors.whole(), scratch.page_table().whole(),
                counts.whole(), mc_table_.whole()},
               CountPush{n}, vk::grid_for(context_, n, 1));
  rec.host_barrier();
  rec.submit_and_wait();
  append_stages(stats.gpu_stages, rec.stage_times());

  // Exclusive scan over blocks, and chunks whose output fits the bound.
  counts.invalidate();
  const uint32_t* c = counts.data<uint32_t>();
  std::vector<uint32_t> offsets(2 * size_t(n));
  const uint64_t max_vertices = max_chunk_bytes_ / (3 * sizeof(float));
  const uint64_t max_triangles = max_chunk_bytes_ / (3 * sizeof(uint32_t));
  std::vector<Chunk> chunks(1);
  uint64_t vertices = 0, triangles = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t nv = c[2 * i], nt = c[2 * i + 1];
    if (vertices + nv > 0xFFFFFFFFull) throw std::runtime_error("the mesh has more than 2^32 vertices");
    offsets[2 * i] = static_cast<uint32_t>(vertices);
    offsets[2 * i + 1] = static_cast<uint32_t>(triangles);
    Chunk* chunk = &chunks.back();
    if (chunk->count > 0 && (chunk->vertices + nv > max_vertices || chunk->triangles + nt > max_triangles)) {
      chunks.push_back({i, 0, vertices, triangles, 0, 0});
      chunk = &chunks.back();
    }
    chunk->count++;
    chunk->vertices += nv;
    chunk->triangles += nt;
    vertices += nv;
    triangles += nt;
  }
  stats.vertices = vertices;
  stats.triangles = triangles;
  stats.chunks = static_cast<uint32_t>(chunks.size());
  mesh.positions.resize(vertices * 3);
  mesh.normals.resize(vertices * 3);
  mesh.colors.resize(vertices * 3);
  mesh.indices.resize(triangles * 3);
  if (vertices == 0) {
    stats.host_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (stats_out) *stats_out = stats;
    return mesh;
  }

  vk::Buffer block_offsets(context_, offsets.size() * sizeof(uint32_t), vk::MemoryUse::Device, "block offsets");
  vk::upload(context_, block_offsets, offsets.data(), offsets.size() * sizeof(uint32_t));
  uint64_t chunk_vertices = 1, chunk_triangles = 1;
  for (const Chunk& ch : chunks) {
    chunk_vertices = std::max(chunk_vertices, ch.vertices);
    chunk_triangles = std::max(chunk_triangles, ch.triangles);
  }
  vk::Buffer positions(context_, chunk_vertices * 3 * sizeof(float), vk::MemoryUse::Readback, "mesh positions");
  vk::Buffer normals(context_, chunk_vertices * 3 * sizeof(float), vk::MemoryUse::Readback, "mesh normals");
  vk::Buffer colors(context_, chunk_vertices * sizeof(uint32_t), vk::MemoryUse::Readback, "mesh colors");
  vk::Buffer indices(context_, chunk_triangles * 3 * sizeof(uint32_t), vk::MemoryUse::Readback, "mesh indices");

  for (const Chunk& ch : chunks) {
    rec.begin();
    rec.mark("mesh emit");
    const EmitPush push{ch.first, ch.count, static_cast<uint32_t>(ch.vertex_base),
                        static_cast<uint32_t>(ch.triangle_base), volume_.voxel_size()};
    rec.dispatch(emit_,
                 {voxel_table.whole(), mesh_blocks.whole(), neighbors.whole(), scratch.page_table().whole(),
                  mc_table_.whole(), block_offsets.whole(), positions.whole(), normals.whole(), colors.whole(),
                  indices.whole()},
                 push, vk::grid_for(context_, ch.count, 1));
    rec.host_barrier();
    rec.submit_and_wait();
    append_stages(stats.gpu_stages, rec.stage_times());
    positions.invalidate();
    normals.invalidate();
    colors.invalidate();
    indices.invalidate();
    std::memcpy(&mesh.positions[ch.vertex_base * 3], positions.mapped(), ch.vertices * 3 * sizeof(float));
    std::memcpy(&mesh.normals[ch.vertex_base * 3], normals.mapped(), ch.vertices * 3 * sizeof(float));
    const uint32_t* rgba = colors.data<uint32_t>();
    for (uint64_t v = 0; v < ch.vertices; ++v) {
      uint8_t* dst = &mesh.colors[(ch.vertex_base + v) * 3];
      dst[0] = rgba[v] & 0xFF;
      dst[1] = (rgba[v] >> 8) & 0xFF;
      dst[2] = (rgba[v] >> 16) & 0xFF;
    }
    std::memcpy(&mesh.indices[ch.triangle_base * 3], indices.mapped(), ch.triangles * 3 * sizeof(uint32_t));
  }
  stats.host_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (stats_out) *stats_out = stats;
  return mesh;
}

}  // namespace semfuse::engine
