#include "engine/mesh/marching_cubes.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <tuple>

#include "engine/mesh/mc_table.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

constexpr uint32_t kNoBlock = 0xFFFFFFFFu;
constexpr uint32_t kRowsPerBlock = 64;

struct MeshBlock {
  int32_t x, y, z;
  uint32_t slot;
};
struct LinkPush {
  uint32_t block_count;
  uint32_t table_capacity;
};
// The push constants every row pass shares (shaders/common/mesh_volume.glsl).
struct MeshPush {
  uint32_t first_block;
  uint32_t block_count;
  uint32_t vertex_base;
  uint32_t triangle_base;
  float voxel_size;
};

// One emit chunk: blocks [first, first + count) and where their output starts.
struct Chunk {
  uint32_t first = 0, count = 0;
  uint64_t vertex_base = 0, triangle_base = 0;
  uint64_t vertices = 0, triangles = 0;
};

// The binding list of the row passes: voxel pages, then 14 single buffers.
std::vector<vk::BindingDesc> row_pass_bindings() {
  std::vector<vk::BindingDesc> b(16);
  b[0].count = kMaxVoxelPages;
  b[10].kind = vk::BindingKind::Uniform;
  return b;
}

}  // namespace

MarchingCubes::MarchingCubes(vk::Context& context, const SparseVolume& volume, uint64_t max_chunk_bytes)
    : context_(context), volume_(volume), max_chunk_bytes_(max_chunk_bytes) {
  link_ = vk::ComputePipeline(context, {"mesh/link_neighbors", vk::storage_bindings(4), sizeof(LinkPush), {}});
  cubes_ = vk::ComputePipeline(context, {"mesh/cubes", row_pass_bindings(), sizeof(MeshPush), {}});
  vertices_ = vk::ComputePipeline(context, {"mesh/vertices", row_pass_bindings(), sizeof(MeshPush), {}});
  prefix_ = vk::ComputePipeline(context, {"mesh/prefix", row_pass_bindings(), sizeof(MeshPush), {}});
  build_voxel_pipelines();
  const std::vector<int32_t> table = mc_table_for_gpu();
  static_assert(kMcGpuRowWidth == 16, "the mesh shaders index the case table in rows of 16");
  mc_table_ = vk::Buffer(context, table.size() * sizeof(int32_t), vk::MemoryUse::Device, "marching cubes table");
  vk::upload(context, mc_table_, table.data(), table.size() * sizeof(int32_t));
  placeholder_ = vk::Buffer(context, 256, vk::MemoryUse::Device, "unused binding");
}

void MarchingCubes::build_voxel_pipelines() {
  if (pipelines_page_count_ == volume_.page_count()) return;
  const std::vector<vk::SpecializationConstant> pool = volume_.voxel_pool_constants();
  occupancy_ = vk::ComputePipeline(context_, {"mesh/occupancy", row_pass_bindings(), sizeof(MeshPush), pool});
  emit_ = vk::ComputePipeline(context_, {"mesh/emit", row_pass_bindings(), sizeof(MeshPush), pool});
  std::vector<vk::SpecializationConstant> with_edges = pool;
  with_edges.push_back({9, 1});
  emit_edges_ = vk::ComputePipeline(context_, {"mesh/emit", row_pass_bindings(), sizeof(MeshPush), with_edges});
  pipelines_page_count_ = volume_.page_count();
}

TriangleMesh MarchingCubes::extract(MeshExtractionStats* stats) { return extract_mesh(nullptr, stats); }

TriangleMesh MarchingCubes::extract(const SemanticFusion& semantics, MeshExtractionStats* stats) {
  return extract_mesh(&semantics, stats);
}

TriangleMesh MarchingCubes::extract_mesh(const SemanticFusion* semantics, MeshExtractionStats* stats_out) {
  const auto start = std::chrono::steady_clock::now();
  build_voxel_pipelines();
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
  const uint64_t row_bytes = uint64_t(n) * kRowsPerBlock * sizeof(uint32_t);
  if (row_bytes > context_.limits().max_storage_buffer_range ||
      uint64_t(n) * 27 * sizeof(uint32_t) > context_.limits().max_storage_buffer_range) {
    throw std::runtime_error("meshing " + std::to_string(n) + " blocks exceeds one storage binding");
  }

  std::vector<MeshBlock> list(n);
  std::vector<uint32_t> mesh_index_of_slot(volume_.block_capacity(), kNoBlock);
  for (uint32_t i = 0; i < n; ++i) {
    list[i] = {blocks[i].first.x, blocks[i].first.y, blocks[i].first.z, blocks[i].second};
    mesh_index_of_slot[blocks[i].second] = i;
  }
  auto device_buffer = [&](uint64_t bytes, const char* name) {
    return vk::Buffer(context_, bytes, vk::MemoryUse::Device, name);
  };
  vk::Buffer mesh_blocks = device_buffer(n * sizeof(MeshBlock), "mesh blocks");
  vk::upload(context_, mesh_blocks, list.data(), n * sizeof(MeshBlock));
  vk::Buffer slot_to_mesh = device_buffer(mesh_index_of_slot.size() * sizeof(uint32_t), "mesh index of slot");
  vk::upload(context_, slot_to_mesh, mesh_index_of_slot.data(), mesh_index_of_slot.size() * sizeof(uint32_t));
  vk::Buffer neighbors = device_buffer(uint64_t(n) * 27 * sizeof(uint32_t), "block neighbours");
  vk::Buffer occupancy = device_buffer(row_bytes, "row occupancy");
  vk::Buffer cubes = device_buffer(row_bytes, "row cubes");
  vk::Buffer vertex_masks = device_buffer(row_bytes, "row vertices");
  vk::Buffer counts = device_buffer(row_bytes, "row counts");
  vk::Buffer prefix = device_buffer(row_bytes, "row prefix");
  vk::Buffer totals(context_, n * sizeof(uint32_t) * 2, vk::MemoryUse::Readback, "block mesh totals");
  vk::Buffer block_offsets = device_buffer(n * sizeof(uint32_t) * 2, "block offsets");

  // Binding list for a row pass; the outputs exist only for emit.
  auto bindings = [&](const vk::Buffer& positions, const vk::Buffer& normals, const vk::Buffer& colors,
                      const vk::Buffer& indices, const vk::Buffer& edges) {
    std::vector<vk::BufferRange> r(volume_.voxel_page_ranges().begin(), volume_.voxel_page_ranges().end());
    for (const vk::Buffer* b : std::initializer_list<const vk::Buffer*>{&mesh_blocks, &neighbors, &occupancy, &cubes, &vertex_masks, &counts, &prefix,
                                &block_offsets, &totals, &mc_table_, &positions, &normals, &colors, &indices, &edges}) {
      r.push_back(b->whole());
    }
    return r;
  };
  const std::vector<vk::BufferRange> counting =
      bindings(placeholder_, placeholder_, placeholder_, placeholder_, placeholder_);
  const MeshPush all{0, n, 0, 0, volume_.voxel_size()};
  const vk::Grid per_block = vk::grid_for(context_, n, 1);

  vk::CommandRecorder rec(context_);
  rec.begin();
  rec.mark("mesh link");
  rec.dispatch(link_, {volume_.hash_table().whole(), mesh_blocks.whole(), slot_to_mesh.whole(), neighbors.whole()},
               LinkPush{n, volume_.hash_capacity()}, vk::grid_for(context_, uint64_t(n) * 27, 64));
  rec.barrier();
  rec.mark("mesh classify");
  rec.dispatch(occupancy_, counting, all, per_block);
  rec.barrier();
  rec.dispatch(cubes_, counting, all, per_block);
  rec.barrier();
  rec.mark("mesh count");
  rec.dispatch(vertices_, counting, all, per_block);
  rec.barrier();
  rec.dispatch(prefix_, counting, all, vk::grid_for(context_, n, 64));
  rec.host_barrier();
  rec.submit_and_wait();
  vk::add_stage_times(stats.gpu_stages, rec.stage_times());

  // Exclusive scan over blocks, and chunks whose output fits the bound.
  totals.invalidate();
  const uint32_t* c = totals.data<uint32_t>();
  std::vector<uint32_t> offsets(2 * size_t(n));
  const uint32_t classes = semantics ? semantics->params().class_count : 0;
  // Each output buffer of a chunk stays within the bound, the per-vertex
  // confidences (classes floats a vertex) included.
  const uint64_t max_vertices = max_chunk_bytes_ / (std::max<uint32_t>(3, classes) * sizeof(float));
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
  if (semantics) {
    mesh.class_count = classes;
    mesh.class_confidences.resize(vertices * classes);
    mesh.reliability.resize(vertices);
  }
  if (vertices == 0) {
    stats.host_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (stats_out) *stats_out = stats;
    return mesh;
  }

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
  vk::Buffer edges, confidences, reliability;
  if (semantics) {
    if (semantic_pipeline_pages_ != semantics->page_count()) {
      std::vector<vk::BindingDesc> b(6);
      b[0].count = kMaxSemanticPages;
      semantic_vertices_ = vk::ComputePipeline(
          context_, {"mesh/semantic_vertices", b, sizeof(uint32_t), semantics->pool_constants()});
      semantic_pipeline_pages_ = semantics->page_count();
    }
    edges = vk::Buffer(context_, chunk_vertices * 4 * sizeof(uint32_t), vk::MemoryUse::Device, "mesh vertex edges");
    confidences = vk::Buffer(context_, chunk_vertices * classes * sizeof(float), vk::MemoryUse::Readback,
                             "mesh vertex confidences");
    reliability = vk::Buffer(context_, chunk_vertices * sizeof(float), vk::MemoryUse::Readback, "mesh vertex reliability");
  }
  const std::vector<vk::BufferRange> emitting =
      bindings(positions, normals, colors, indices, semantics ? edges : placeholder_);

  for (const Chunk& ch : chunks) {
    rec.begin();
    rec.mark("mesh emit");
    const MeshPush push{ch.first, ch.count, static_cast<uint32_t>(ch.vertex_base),
                        static_cast<uint32_t>(ch.triangle_base), volume_.voxel_size()};
    rec.dispatch(semantics ? emit_edges_ : emit_, emitting, push, vk::grid_for(context_, ch.count, 1));
    if (semantics && ch.vertices > 0) {
      rec.barrier();
      rec.mark("mesh semantics");
      std::vector<vk::BufferRange> r(semantics->page_ranges().begin(), semantics->page_ranges().end());
      r.insert(r.end(), {volume_.slot_records().whole(), edges.whole(), confidences.whole(), reliability.whole(),
                         volume_.counters().whole()});
      rec.dispatch(semantic_vertices_, r, static_cast<uint32_t>(ch.vertices), vk::grid_for(context_, ch.vertices, 64));
    }
    rec.host_barrier();
    rec.submit_and_wait();
    vk::add_stage_times(stats.gpu_stages, rec.stage_times());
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
    if (semantics) {
      confidences.invalidate();
      reliability.invalidate();
      std::memcpy(&mesh.class_confidences[ch.vertex_base * classes], confidences.mapped(),
                  ch.vertices * classes * sizeof(float));
      std::memcpy(&mesh.reliability[ch.vertex_base], reliability.mapped(), ch.vertices * sizeof(float));
    }
  }
  stats.host_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (stats_out) *stats_out = stats;
  return mesh;
}

}  // namespace semfuse::engine
