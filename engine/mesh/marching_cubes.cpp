#include "engine/mesh/marching_cubes.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "engine/mesh/mc_table.h"
#include "engine/mesh/mesh_passes.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

constexpr uint32_t kRowsPerBlock = 64;
constexpr uint32_t kNeighbors = 27;

using mesh_passes::MeshPush;

// One emit chunk: `count` consecutive blocks and where their output starts.
struct Chunk {
  uint32_t count = 0;
  uint32_t emit_first = 0, emit_count = 0;  // its blocks with output, in the emit list
  uint64_t vertex_base = 0, triangle_base = 0;
  uint64_t vertices = 0, triangles = 0;
};

// Each block's neighbours at offsets -1 .. 1 (itself included) as list
// indices, `n` (the empty stand-in, which is its own neighbour) where
// absent. `coords` holds x, y, z of the n blocks. On the host: a dense grid
// over the blocks' bounding box where that is small, which is far cheaper
// than 27 hash-table probes per block on the device; a hash map otherwise.
std::vector<uint32_t> link_neighbors(const std::vector<BlockCoord>& coords) {
  const uint32_t n = static_cast<uint32_t>(coords.size());
  std::vector<uint32_t> out((size_t(n) + 1) * kNeighbors, n);
  int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
  for (const BlockCoord& c : coords) {
    const int64_t v[3] = {c.x, c.y, c.z};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k] - 1);
      hi[k] = std::max(hi[k], v[k] + 1);
    }
  }
  const int64_t ex = hi[0] - lo[0] + 1, ey = hi[1] - lo[1] + 1, ez = hi[2] - lo[2] + 1;
  if (ex * ey * ez <= 64 * int64_t(n) + 4096) {
    std::vector<uint32_t> grid(size_t(ex * ey * ez), n);
    auto cell = [&](int64_t x, int64_t y, int64_t z) { return size_t(((z - lo[2]) * ey + (y - lo[1])) * ex + (x - lo[0])); };
    for (uint32_t i = 0; i < n; ++i) grid[cell(coords[i].x, coords[i].y, coords[i].z)] = i;
    for (uint32_t i = 0; i < n; ++i) {
      uint32_t* dst = &out[size_t(i) * kNeighbors];
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) *dst++ = grid[cell(coords[i].x + dx, coords[i].y + dy, coords[i].z + dz)];
    }
    return out;
  }
  auto key = [](int64_t x, int64_t y, int64_t z) {
    return (uint64_t(z + (1 << 21)) << 44) | (uint64_t(y + (1 << 21)) << 22) | uint64_t(x + (1 << 21));
  };
  std::unordered_map<uint64_t, uint32_t> index;
  index.reserve(n);
  for (uint32_t i = 0; i < n; ++i) index.emplace(key(coords[i].x, coords[i].y, coords[i].z), i);
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t* dst = &out[size_t(i) * kNeighbors];
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = index.find(key(coords[i].x + dx, coords[i].y + dy, coords[i].z + dz));
          *dst++ = it == index.end() ? n : it->second;
        }
  }
  return out;
}

}  // namespace

MarchingCubes::MarchingCubes(vk::Context& context, const SparseVolume& volume, uint64_t max_chunk_bytes,
                             uint64_t max_samples_bytes, uint64_t max_array_bytes)
    : context_(context),
      volume_(volume),
      max_chunk_bytes_(max_chunk_bytes),
      max_samples_bytes_(vk::max_binding_bytes(context, max_samples_bytes)),
      max_array_bytes_(vk::max_binding_bytes(context, max_array_bytes)) {
  build_voxel_pipelines(false, false);
  const std::vector<int32_t> table = mc_table_for_gpu();
  static_assert(kMcGpuRowWidth == 16, "the mesh shaders index the case table in rows of 16");
  mc_table_ = vk::Buffer(context, table.size() * sizeof(int32_t), vk::MemoryUse::Device, "marching cubes table");
  vk::upload(context, mc_table_, table.data(), table.size() * sizeof(int32_t));
  recorder_ = std::make_unique<vk::CommandRecorder>(context);
  warm_up();
}

void MarchingCubes::warm_up() {
  // lavapipe finishes building a pipeline at its first dispatch (about
  // 0.5 ms each here), so every pass runs once now, over nothing, and
  // extract() pays only for its work.
  for (vk::Buffer* b : {&mesh_blocks_, &neighbors_, &block_offsets_, &emit_blocks_}) scratch(*b, 256, vk::MemoryUse::Upload, "mesh input");
  for (vk::Buffer* b : {&occupancy_rows_, &samples_, &cube_masks_, &cube_configs_, &vertex_rows_, &vertex_list_,
                        &vertex_edges_}) {
    scratch(*b, 256, vk::MemoryUse::Device, "mesh scratch");
  }
  for (vk::Buffer* b : {&block_totals_, &vertices_out_, &normals_out_, &triangles_out_}) {
    scratch(*b, 256, vk::MemoryUse::Readback, "mesh output");
  }
  const vk::PassResources r = resources();
  const MeshPush nothing = push(0, 0, 0, 0, 0);
  vk::CommandRecorder& rec = *recorder_;
  rec.begin();
  for (const vk::ComputePipeline* p : {&occupancy_, &cubes_, &vertices_, &emit_, &emit_vertices_, &emit_vertices_edges_}) {
    rec.dispatch(*p, r, nothing, vk::Grid{});
    rec.barrier();  // the passes share their buffers, as in extract()
  }
  rec.submit_and_wait();
}

mesh_passes::MeshPush MarchingCubes::push(uint32_t first, uint32_t count, uint32_t empty_block,
                                          uint32_t vertex_base, uint32_t triangle_base) const {
  return MeshPush{first,
                  count,
                  empty_block,
                  vertex_base,
                  triangle_base,
                  volume_.voxel_size(),
                  {occupancy_rows_.device_address(), neighbors_.device_address(), cube_masks_.device_address(),
                   cube_configs_.device_address(), vertex_rows_.device_address()}};
}

vk::PassResources MarchingCubes::resources() const {
  // An array larger than one binding is bound in part (the passes that
  // read it by address need a valid binding all the same).
  auto bound = [&](const vk::Buffer& b) {
    return b.range(0, std::min<uint64_t>(b.size(), context_.limits().max_storage_buffer_range));
  };
  vk::PassResources r;
  volume_.voxel_pool().bind(r, "VoxelPool", "VoxelPage", "voxel_texels");
  r.set("MeshBlocks", mesh_blocks_.whole())
      .set("Neighbors", bound(neighbors_))
      .set("Occupancy", bound(occupancy_rows_))
      .set("Samples", samples_.whole())
      .set("CubeMasks", bound(cube_masks_))
      .set("VertexRows", bound(vertex_rows_))
      .set("BlockOffsets", block_offsets_.whole())
      .set("BlockTotals", block_totals_.whole())
      .set("McTable", mc_table_.whole())
      .set("CubeConfigs", bound(cube_configs_))
      .set("VertexList", vertex_list_.whole())
      .set("Triangles", triangles_out_.whole())
      .set("EmitBlocks", emit_blocks_.whole())
      .set("Vertices", vertices_out_.whole())
      .set("Normals", normals_out_.whole())
      .set("VertexEdges", vertex_edges_.whole());
  return r;
}

void MarchingCubes::build_voxel_pipelines(bool samples_in_pool, bool arrays_by_address) {
  if (occupancy_.valid() && pipelines_access_ == volume_.voxel_access() &&
      pipelines_samples_in_pool_ == samples_in_pool && pipelines_arrays_by_address_ == arrays_by_address) {
    return;
  }
  std::vector<vk::SpecializationConstant> pool = volume_.voxel_pool_constants();
  pool.push_back({10, samples_in_pool ? 1u : 0u});
  pool.push_back({15, arrays_by_address ? 1u : 0u});
  // Every pass reads the voxel pool, so every one is specialised on its
  // access.
  occupancy_ = vk::ComputePipeline(context_, mesh_passes::kOccupancy, pool);
  cubes_ = vk::ComputePipeline(context_, mesh_passes::kCubes, pool);
  vertices_ = vk::ComputePipeline(context_, mesh_passes::kVertices, pool);
  emit_ = vk::ComputePipeline(context_, mesh_passes::kEmit, pool);
  emit_vertices_ = vk::ComputePipeline(context_, mesh_passes::kEmitVertices, pool);
  std::vector<vk::SpecializationConstant> with_edges = pool;
  with_edges.push_back({9, 1});
  emit_vertices_edges_ = vk::ComputePipeline(context_, mesh_passes::kEmitVertices, with_edges);
  pipelines_access_ = volume_.voxel_access();
  pipelines_samples_in_pool_ = samples_in_pool;
  pipelines_arrays_by_address_ = arrays_by_address;
}

vk::Buffer& MarchingCubes::scratch(vk::Buffer& buffer, uint64_t bytes, vk::MemoryUse use, const char* name) {
  bytes = std::max<uint64_t>(bytes, 256);
  if (buffer.valid() && buffer.size() >= bytes) return buffer;
  // Headroom so a volume that grows a little does not reallocate every
  // call, within one binding.
  const uint64_t limit = context_.limits().max_storage_buffer_range;
  const uint64_t size = std::max(bytes, std::min(limit, bytes + bytes / 4));
  buffer = vk::Buffer(context_, size, use, name);
  return buffer;
}

TriangleMesh MarchingCubes::extract(const std::vector<VoxelLayer*>& layers, MeshExtractionStats* stats_out) {
  const Stopwatch clock;
  MeshExtractionStats stats;
  TriangleMesh mesh;

  // The blocks in mesh order, (z, y, x), which is the order of their packed
  // keys; read straight from the table where the host can see it.
  std::vector<std::pair<uint64_t, uint32_t>> blocks;
  const vk::Buffer& table = volume_.hash_table();
  if (table.mapped()) {
    table.invalidate();
    const HashEntry* entries = table.data<HashEntry>();
    blocks.reserve(volume_.live_blocks());
    for (uint32_t i = 0; i < volume_.hash_capacity(); ++i) {
      if ((entries[i].key >> 63) == 0 && entries[i].slot != kSlotUnassigned) blocks.emplace_back(entries[i].key, entries[i].slot);
    }
  } else {
    for (const auto& [coord, slot] : volume_.download_block_slots()) blocks.emplace_back(pack_block_key(coord), slot);
  }
  std::sort(blocks.begin(), blocks.end());
  const uint32_t n = static_cast<uint32_t>(blocks.size());
  stats.blocks = n;
  if (n == 0) {
    if (stats_out) *stats_out = stats;
    return mesh;
  }
  // n blocks and the empty stand-in. The samples (2 KiB a block) are kept
  // while they fit their bound; past it the passes read the pool. The other
  // per-block arrays take at most 512 bytes a block and must fit a binding.
  const uint64_t m = uint64_t(n) + 1;
  // Past one binding the row arrays (512 bytes a block) and the neighbour
  // lists (108) are reached by address; every other per-block array takes
  // 16 bytes a block or less, within one binding at any count the volume
  // allows.
  const bool arrays_by_address = m * kRowsPerBlock * 2 * sizeof(uint32_t) > max_array_bytes_ ||
                                 m * kNeighbors * sizeof(uint32_t) > max_array_bytes_;
  const bool samples_in_pool = m * 512 * sizeof(float) > max_samples_bytes_;
  build_voxel_pipelines(samples_in_pool, arrays_by_address);

  std::vector<BlockCoord> coords(n);
  std::vector<uint32_t> list(4 * m, 0);
  for (uint32_t i = 0; i < n; ++i) {
    coords[i] = unpack_block_key(blocks[i].first);
    list[4 * i] = static_cast<uint32_t>(coords[i].x);
    list[4 * i + 1] = static_cast<uint32_t>(coords[i].y);
    list[4 * i + 2] = static_cast<uint32_t>(coords[i].z);
    list[4 * i + 3] = blocks[i].second;
  }
  const std::vector<uint32_t> links = link_neighbors(coords);
  // Host-written inputs live in upload memory the shaders read directly.
  auto host_input = [&](vk::Buffer& buffer, const void* data, uint64_t bytes, const char* name) {
    scratch(buffer, bytes, vk::MemoryUse::Upload, name);
    std::memcpy(buffer.mapped(), data, bytes);
    buffer.flush();
  };
  host_input(mesh_blocks_, list.data(), list.size() * sizeof(uint32_t), "mesh blocks");
  host_input(neighbors_, links.data(), links.size() * sizeof(uint32_t), "block neighbours");
  scratch(occupancy_rows_, m * kRowsPerBlock * sizeof(uint32_t), vk::MemoryUse::Device, "row occupancy");
  if (!samples_in_pool) scratch(samples_, m * 512 * sizeof(float), vk::MemoryUse::Device, "tsdf samples");
  scratch(cube_masks_, m * kRowsPerBlock * 2 * sizeof(uint32_t), vk::MemoryUse::Device, "row cube masks");
  scratch(cube_configs_, m * kRowsPerBlock * 2 * sizeof(uint32_t), vk::MemoryUse::Device, "row cube configurations");
  scratch(vertex_rows_, m * kRowsPerBlock * 2 * sizeof(uint32_t), vk::MemoryUse::Device, "row vertices");
  scratch(block_offsets_, m * 2 * sizeof(uint32_t), vk::MemoryUse::Upload, "block offsets");
  scratch(block_totals_, m * 2 * sizeof(uint32_t), vk::MemoryUse::Readback, "block mesh totals");

  // Outputs of a chunk: 16 bytes a vertex in each of two buffers (and each
  // layer's per-vertex attributes), 16 a triangle.
  uint64_t vertex_bytes = 16;
  for (const VoxelLayer* layer : layers) vertex_bytes = std::max<uint64_t>(vertex_bytes, layer->bytes_per_vertex());
  const uint64_t max_vertices = max_chunk_bytes_ / vertex_bytes;
  const uint64_t max_triangles = max_chunk_bytes_ / 16;

  const MeshPush all = push(0, static_cast<uint32_t>(m), n, 0, 0);

  vk::CommandRecorder& rec = *recorder_;
  rec.set_timing(timing_);
  {
    const vk::PassResources counting = resources();
    rec.begin();
    rec.mark("mesh classify");
    rec.dispatch(occupancy_, counting, all, vk::grid_for(context_, m, 4));
    rec.barrier();
    rec.dispatch(cubes_, counting, all, vk::grid_for(context_, m, 8));
    rec.barrier();
    rec.mark("mesh count");
    rec.dispatch(vertices_, counting, all, vk::grid_for(context_, m, 8));
    rec.host_barrier();
    rec.submit_and_wait();
    vk::add_stage_times(stats.gpu_stages, rec.stage_times());
  }

  // Exclusive scan over blocks, and chunks whose output fits the bound.
  block_totals_.invalidate();
  const uint32_t* c = block_totals_.data<uint32_t>();
  uint32_t* offsets = block_offsets_.data<uint32_t>();
  // Only blocks with vertices or triangles run emit.
  std::vector<uint32_t> emit_list;
  emit_list.reserve(n);
  std::vector<Chunk> chunks(1);
  uint64_t vertices = 0, triangles = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t nv = c[2 * i], nt = c[2 * i + 1];
    if (vertices + nv > 0xFFFFFFFFull || triangles + nt > 0xFFFFFFFFull) {
      throw std::runtime_error("the mesh has more than 2^32 vertices or triangles");
    }
    offsets[2 * i] = static_cast<uint32_t>(vertices);
    offsets[2 * i + 1] = static_cast<uint32_t>(triangles);
    Chunk* chunk = &chunks.back();
    if (chunk->count > 0 && (chunk->vertices + nv > max_vertices || chunk->triangles + nt > max_triangles)) {
      chunks.push_back({0, static_cast<uint32_t>(emit_list.size()), 0, vertices, triangles, 0, 0});
      chunk = &chunks.back();
    }
    if (nv + nt > 0) {
      emit_list.push_back(i);
      chunk->emit_count++;
    }
    chunk->count++;
    chunk->vertices += nv;
    chunk->triangles += nt;
    vertices += nv;
    triangles += nt;
  }
  offsets[2 * n] = offsets[2 * n + 1] = 0;
  block_offsets_.flush();
  stats.vertices = vertices;
  stats.triangles = triangles;
  stats.chunks = static_cast<uint32_t>(chunks.size());
  mesh.positions.resize(vertices * 3);
  mesh.normals.resize(vertices * 3);
  mesh.colors.resize(vertices * 3);
  mesh.indices.resize(triangles * 3);
  uint64_t chunk_vertices = 1, chunk_triangles = 1;
  for (const Chunk& ch : chunks) {
    chunk_vertices = std::max(chunk_vertices, ch.vertices);
    chunk_triangles = std::max(chunk_triangles, ch.triangles);
  }
  for (VoxelLayer* layer : layers) layer->begin_mesh(mesh, vertices, chunk_vertices);
  if (vertices == 0) {
    stats.host_ms = clock.elapsed_ms();
    if (stats_out) *stats_out = stats;
    return mesh;
  }

  scratch(vertex_list_, chunk_vertices * sizeof(uint32_t), vk::MemoryUse::Device, "mesh vertex list");
  scratch(vertices_out_, chunk_vertices * 4 * sizeof(uint32_t), vk::MemoryUse::Readback, "mesh vertices");
  scratch(normals_out_, chunk_vertices * 4 * sizeof(float), vk::MemoryUse::Readback, "mesh normals");
  scratch(triangles_out_, chunk_triangles * 4 * sizeof(uint32_t), vk::MemoryUse::Readback, "mesh triangles");
  if (!layers.empty()) {
    scratch(vertex_edges_, chunk_vertices * 4 * sizeof(uint32_t), vk::MemoryUse::Device, "mesh vertex edges");
  }
  host_input(emit_blocks_, emit_list.data(), emit_list.size() * sizeof(uint32_t), "emit blocks");
  const vk::PassResources emitting = resources();
  // What the layers' vertex passes bind: the edges, the row generations, the slots.
  vk::PassResources layer_resources;
  if (!layers.empty()) {
    layer_resources.set("VertexEdges", vertex_edges_.whole()).set("Slots", volume_.slot_records().whole());
    if (const BlockPool* rows = volume_.layer_rows()) {
      layer_resources.set("LayerRows", rows->page_table()).set("LayerRowsPage", rows->first_page());
    }
  }

  for (const Chunk& ch : chunks) {
    rec.begin();
    rec.mark("mesh emit");
    const uint32_t vertex_base = static_cast<uint32_t>(ch.vertex_base);
    const uint32_t triangle_base = static_cast<uint32_t>(ch.triangle_base);
    rec.dispatch(emit_, emitting,
                 push(ch.emit_first, ch.emit_count, n, vertex_base, triangle_base),
                 vk::grid_for(context_, ch.emit_count, 4));
    if (ch.vertices > 0) {
      rec.barrier();
      rec.mark("mesh vertices");
      rec.dispatch(layers.empty() ? emit_vertices_ : emit_vertices_edges_, emitting,
                   push(0, static_cast<uint32_t>(ch.vertices), n, vertex_base, triangle_base),
                   vk::grid_for(context_, ch.vertices, 64));
    }
    const LayerVertices layer_chunk{layer_resources, ch.vertex_base, static_cast<uint32_t>(ch.vertices)};
    if (ch.vertices > 0) {
      for (VoxelLayer* layer : layers) {
        rec.barrier();
        layer->record_vertices(rec, layer_chunk);
      }
    }
    rec.host_barrier();
    rec.submit_and_wait();
    vk::add_stage_times(stats.gpu_stages, rec.stage_times());
    vertices_out_.invalidate();
    normals_out_.invalidate();
    triangles_out_.invalidate();
    // The device writes 16-byte records (one store each); unpack them.
    const uint32_t* vo = vertices_out_.data<uint32_t>();
    const float* no = normals_out_.data<float>();
    float* pos = &mesh.positions[ch.vertex_base * 3];
    float* nrm = &mesh.normals[ch.vertex_base * 3];
    uint8_t* rgb = &mesh.colors[ch.vertex_base * 3];
    for (uint64_t v = 0; v < ch.vertices; ++v) {
      std::memcpy(pos + 3 * v, vo + 4 * v, 3 * sizeof(float));
      std::memcpy(nrm + 3 * v, no + 4 * v, 3 * sizeof(float));
      const uint32_t color = vo[4 * v + 3];
      rgb[3 * v] = color & 0xFF;
      rgb[3 * v + 1] = (color >> 8) & 0xFF;
      rgb[3 * v + 2] = (color >> 16) & 0xFF;
    }
    const uint32_t* to = triangles_out_.data<uint32_t>();
    uint32_t* idx = &mesh.indices[ch.triangle_base * 3];
    for (uint64_t t = 0; t < ch.triangles; ++t) std::memcpy(idx + 3 * t, to + 4 * t, 3 * sizeof(uint32_t));
    if (ch.vertices > 0) {
      for (const VoxelLayer* layer : layers) layer->read_vertices(mesh, layer_chunk);
    }
  }
  stats.host_ms = clock.elapsed_ms();
  if (stats_out) *stats_out = stats;
  return mesh;
}

}  // namespace semfuse::engine
