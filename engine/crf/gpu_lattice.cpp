#include "engine/crf/gpu_lattice.h"

#include "engine/crf/crf_passes.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "engine/crf/crf_passes.h"
#include "engine/crf/lattice_constants.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

constexpr uint32_t kNone = 0xFFFFFFFFu;
// A lattice point's splat list is one loop in one invocation: far below
// lavapipe's 65,535-iteration cut.
constexpr uint32_t kMaxListLength = 32768;
constexpr uint32_t kMaxHashCapacity = 1u << 24;

// shaders/crf/lattice.glsl: LatticeParams (std140).
struct LatticeParamsGpu {
  uint32_t info[4];
  float scale[8];
  int32_t key_min[8];
  uint32_t key_shift[8];
  uint32_t key_bits[8];
};

vk::Buffer device_buffer(vk::Context& context, uint64_t bytes, const char* name) {
  return vk::Buffer(context, std::max<uint64_t>(bytes, 16), vk::MemoryUse::Device, name);
}

// Key fields from the features' bounding box: elevated coordinate j is
// sum_{k >= j} s_k f_k - j s_{j-1} f_{j-1}; a key coordinate lies within
// 3 (d + 1) of it (nearest remainder-0 point, rank fix-up, simplex offset).
void key_layout(std::span<const float> features, uint32_t d, uint32_t group_count, LatticeParamsGpu& p) {
  const size_t n = features.size() / d;
  std::vector<double> lo(d, std::numeric_limits<double>::max()), hi(d, -std::numeric_limits<double>::max());
  for (size_t i = 0; i < n; ++i) {
    for (uint32_t k = 0; k < d; ++k) {
      const double f = features[i * d + k];
      if (!std::isfinite(f)) throw std::invalid_argument("a CRF feature is not finite (vertex " + std::to_string(i) + ")");
      lo[k] = std::min(lo[k], f);
      hi[k] = std::max(hi[k], f);
    }
  }
  std::vector<double> s(d);
  for (uint32_t k = 0; k < d; ++k) s[k] = p.scale[k] = lattice_scale(d, k);
  uint32_t shift = 0;
  for (uint32_t j = 0; j < d; ++j) {
    double emin = 0, emax = 0;
    auto add = [&](double c, uint32_t k) {
      emin += std::min(c * lo[k], c * hi[k]);
      emax += std::max(c * lo[k], c * hi[k]);
    };
    for (uint32_t k = j; k < d; ++k) add(s[k], k);
    if (j > 0) add(-double(j) * s[j - 1], j - 1);
    const double margin = 3.0 * (d + 1);
    const double kmin = std::floor(emin - margin), kmax = std::ceil(emax + margin);
    if (kmin < -1e9 || kmax > 1e9) {
      throw std::invalid_argument("the CRF's " + std::to_string(d) + "-D features reach " +
                                  std::to_string(std::max(-kmin, kmax)) +
                                  " lattice units, past 1e9: positions, normals or colours far out of range, or a "
                                  "kernel width (theta) too small");
    }
    const uint64_t range = uint64_t(kmax - kmin) + 1;
    const uint32_t bits = std::max<uint32_t>(1, uint32_t(std::bit_width(range)));
    p.key_min[j] = int32_t(kmin);
    p.key_shift[j] = shift;
    p.key_bits[j] = bits;
    shift += bits;
  }
  const uint32_t group_bits = group_count > 1 ? uint32_t(std::bit_width(group_count - 1)) : 0;
  if (shift + group_bits > 63) {
    throw std::invalid_argument("the CRF's " + std::to_string(d) + "-D features span too wide a range for 64-bit lattice keys (" +
                                std::to_string(shift + group_bits) +
                                " bits needed): the scene is too large for these kernel widths");
  }
  p.info[3] = shift;
}

// The order in which the splat visits lattice points: each window of
// kSplatWindow consecutive points (numbered as points created them, so
// near each other in space and memory) sorted by list length, longest
// first, ties by number. Lavapipe runs a loop until the longest of its 8
// lanes is done: in creation order only 21-59% of the lanes' iterations did
// work on a 1M-vertex room, sorted windows of 256 raise that to 83-97%,
// and sorting the whole lattice (no windows) tripled the splat's time by
// scattering its reads.
constexpr uint32_t kSplatWindow = 256;

std::vector<uint32_t> splat_order(const std::vector<uint32_t>& sizes) {
  std::vector<uint32_t> order(sizes.size());
  for (uint32_t l = 0; l < order.size(); ++l) order[l] = l;
  for (size_t a = 0; a < order.size(); a += kSplatWindow) {
    const auto end = order.begin() + std::min(order.size(), a + kSplatWindow);
    std::sort(order.begin() + a, end, [&](uint32_t x, uint32_t y) { return sizes[x] != sizes[y] ? sizes[x] > sizes[y] : x < y; });
  }
  return order;
}

}  // namespace

uint32_t filter_pass_groups(uint64_t points, uint64_t max_binding_bytes) {
  for (uint32_t groups : {kGroupsPerPass, 4u, 2u}) {
    if (points * pair_bytes_per_point(groups) <= max_binding_bytes) return groups;
  }
  throw std::invalid_argument("the CRF takes at most " + std::to_string(max_binding_bytes / pair_bytes_per_point(2)) +
                              " vertices on this device (got " + std::to_string(points) + ")");
}

LatticeScratch make_lattice_scratch(vk::Context& context, uint32_t lattice_points, uint32_t groups,
                                    uint64_t window_bytes) {
  if (groups < 1 || groups > kGroupsPerPass) throw std::invalid_argument("lattice scratch: 1 .. 6 channel groups a pass");
  const auto& limits = context.limits();
  const uint64_t point_bytes = pair_bytes_per_point(groups);
  const uint64_t bytes = uint64_t(lattice_points) * point_bytes;
  const uint64_t most_points =
      std::min<uint64_t>(uint64_t(limits.max_texel_buffer_elements) * 16, limits.max_buffer_size) / point_bytes;
  if (lattice_points > most_points) {
    throw std::invalid_argument("the CRF lattice has " + std::to_string(lattice_points) + " points, more than the " +
                                std::to_string(most_points) + " one texel view holds on this device");
  }
  const uint64_t window = vk::max_binding_bytes(context, window_bytes);
  LatticeScratch s;
  s.groups = groups;
  // Whole windows of the splat order, which permutes lattice points only
  // within them.
  s.window_points = uint32_t(std::max<uint64_t>(window / point_bytes / kSplatWindow, 1) * kSplatWindow);
  s.buffers.reserve(2);
  for (int i = 0; i < 2; ++i) {
    s.buffers.push_back(device_buffer(context, std::max<uint64_t>(bytes, 16), "lattice values"));
    s.texels.emplace_back(context, s.buffers.back(), VK_FORMAT_R32G32B32A32_UINT, 16);
  }
  return s;
}

ChannelPairs make_channel_pairs(vk::Context& context, uint32_t points, uint32_t groups, uint32_t groups_per_chunk) {
  if (groups_per_chunk < 1 || groups_per_chunk > kGroupsPerPass) throw std::invalid_argument("channel pairs: 1 .. 6 groups a chunk");
  ChannelPairs p;
  p.groups_per_chunk = groups_per_chunk;
  const uint32_t chunks = (groups + groups_per_chunk - 1) / groups_per_chunk;
  p.buffers.reserve(chunks);
  for (uint32_t c = 0; c < chunks; ++c) {
    const uint32_t pairs = (std::min(groups_per_chunk, groups - c * groups_per_chunk) + 1) / 2;
    p.buffers.push_back(device_buffer(context, uint64_t(points) * pairs * 16, "channel pairs"));
    p.texels.emplace_back(context, p.buffers.back(), VK_FORMAT_R32G32B32A32_UINT, 16);
  }
  return p;
}

void record_pack_pairs(vk::CommandRecorder& rec, CrfPipelines& pipelines, const ChannelGroups& values,
                       const ChannelPairs& pairs, uint32_t points) {
  const uint32_t G = uint32_t(values.buffers.size()), chunk = pairs.groups_per_chunk;
  if (chunk < 1 || pairs.buffers.size() != (G + chunk - 1) / chunk) {
    throw std::invalid_argument("record_pack_pairs: pairs do not match the groups");
  }
  for (uint32_t g = 0; g < G; g += chunk) {
    const uint32_t count = std::min(chunk, G - g);
    std::vector<vk::BufferRange> groups;
    for (uint32_t i = 0; i < kGroupsPerPass; ++i) groups.push_back(values.buffers[g + std::min(i, count - 1)]->whole());
    vk::PassResources r;
    crf_passes::set_channel_groups(r, "Values", groups);
    r.set("Pairs", pairs.buffers[g / chunk].whole());
    rec.dispatch(pipelines.get(crf_passes::kPackPairs, {{1, count}}), r, crf_passes::PointsPush{points},
                 vk::grid_for(rec.context(), points, 64));
  }
}

GpuLattice::GpuLattice(vk::Context& context, CrfPipelines& pipelines, std::span<const float> features, uint32_t dims,
                       std::span<const uint32_t> groups, uint32_t group_count, const LatticeTargets* targets,
                       uint64_t list_window_bytes)
    : context_(context),
      pipelines_(pipelines),
      dims_(dims),
      list_window_bytes_(vk::max_binding_bytes(context, list_window_bytes)) {
  const Stopwatch clock;
  if (dims < kMinLatticeDims || dims > kMaxLatticeDims) {
    throw std::invalid_argument("the permutohedral lattice takes 3 .. 7 feature dimensions, not " + std::to_string(dims));
  }
  if (features.size() % dims != 0) throw std::invalid_argument("lattice features are not N x d");
  const uint64_t n = features.size() / dims;
  const uint64_t max_points = context.limits().max_storage_buffer_range / 16;
  if (n == 0) throw std::invalid_argument("a lattice needs at least one point");
  // Per-point tables are N x 16 bytes in one binding; the splat lists
  // N (d + 1) texels of one view.
  const uint64_t by_lists = std::min<uint64_t>(context.limits().max_texel_buffer_elements,
                                               context.limits().max_buffer_size / 8) / (dims + 1);
  if (n > max_points || n > by_lists) {
    throw std::invalid_argument("the CRF lattice takes at most " + std::to_string(std::min(max_points, by_lists)) +
                                " points in " + std::to_string(dims) + "-D on this device (got " + std::to_string(n) + ")");
  }
  points_ = uint32_t(n);
  if (!groups.empty() && groups.size() != n) throw std::invalid_argument("lattice groups: one per point");
  if (group_count < 1 || group_count > 256) throw std::invalid_argument("lattice groups: 1 .. 256");
  for (uint32_t g : groups) {
    if (g >= group_count) throw std::invalid_argument("lattice group id beyond the group count");
  }
  if (targets) {
    if (groups.empty() || dims + 1 > 4 || targets->count < 1 || targets->count > 4 ||
        targets->table.size() != size_t(group_count) * 4 || targets->point_weights.size() != n * 4) {
      throw std::invalid_argument("lattice targets need groups, d <= 3, 1 .. 4 targets and sizes that match");
    }
    targets_ = targets->count;
  }
  placeholder_ = device_buffer(context, 256, "unused binding");
  // Room for 3N lattice points at a load of 3/4 or less. A lattice may have
  // up to N (d + 1) points; the paper's kernel widths give 0.08-0.39 N on a
  // 1M-vertex synthetic room, but 2.3-2.6 N for the smoothness kernel of a
  // real marching-cubes mesh, whose normals are noisy. A fuller table is
  // rebuilt twice as large. A table sized for the worst case was 3.5x
  // larger on the room, and filling and first touching it cost the build
  // 0.2-0.4 s; at half load, real meshes of 0.8-2M vertices built their
  // smoothness lattice twice (build 2.7-3.2 -> 2.3-2.5 s at 844k vertices).
  uint64_t capacity = std::bit_ceil(std::max<uint64_t>(1024, 4 * n));
  capacity = std::min<uint64_t>(capacity, kMaxHashCapacity);
  while (!build(features, groups, group_count, targets, uint32_t(capacity))) {
    if (capacity >= kMaxHashCapacity) {
      throw std::runtime_error("the CRF lattice needs more than " + std::to_string(kMaxHashCapacity / 2) +
                               " lattice points (" + std::to_string(n) + " points in " + std::to_string(dims) + "-D)");
    }
    capacity *= 2;
    ++stats_.rebuilds;
  }
  stats_.host_ms = clock.elapsed_ms();
}

bool GpuLattice::build(std::span<const float> features, std::span<const uint32_t> groups, uint32_t group_count,
                       const LatticeTargets* targets, uint32_t capacity) {
  const uint32_t d = dims_, n = points_;
  const uint32_t max_lattice = capacity / 4 * 3;
  LatticeParamsGpu params{};
  params.info[0] = n;
  params.info[1] = capacity;
  params.info[2] = max_lattice;
  key_layout(features, d, groups.empty() ? 1 : group_count, params);
  stats_.hash_capacity = capacity;

  views_.clear();  // the views go before their buffers
  vk::Buffer uniform = device_buffer(context_, sizeof(params), "lattice params");
  vk::upload(context_, uniform, &params, sizeof(params));
  vk::Buffer feature_buffer = device_buffer(context_, features.size_bytes(), "lattice features");
  vk::upload(context_, feature_buffer, features.data(), features.size_bytes());
  vk::Buffer group_buffer = device_buffer(context_, uint64_t(n) * 4, "lattice groups");
  if (!groups.empty()) vk::upload(context_, group_buffer, groups.data(), groups.size_bytes());
  vk::Buffer hash_keys = device_buffer(context_, uint64_t(capacity) * 8, "lattice hash keys");
  vk::Buffer hash_values = device_buffer(context_, uint64_t(capacity) * 4, "lattice hash values");
  vk::Buffer lattice_keys = device_buffer(context_, uint64_t(max_lattice) * 8, "lattice keys");
  vk::Buffer counts = device_buffer(context_, uint64_t(max_lattice) * 4, "lattice list sizes");
  vk::Buffer counters(context_, 16, vk::MemoryUse::Readback, "lattice counters");
  for (int k = 0; k < 2; ++k) {
    slice_index_[k] = device_buffer(context_, uint64_t(n) * 16, "lattice slice index");
    slice_weight_[k] = device_buffer(context_, uint64_t(n) * 16, "lattice slice weight");
  }
  self_weight_ = device_buffer(context_, uint64_t(n) * 4, "lattice self weight");

  const std::vector<vk::SpecializationConstant> dim_constant{{0, d}};
  const vk::Grid per_point = vk::grid_for(context_, n, 64);
  vk::CommandRecorder rec(context_);
  rec.begin();
  rec.mark("crf lattice embed");
  rec.fill(hash_keys, 0xFFFFFFFFu);
  rec.fill(counts, 0u);
  rec.fill(counters, 0u);
  rec.barrier();
  const float gain = lattice_gain(d);
  const vk::TexelView feature_texels(context_, feature_buffer, VK_FORMAT_R32_SFLOAT, 4);
  vk::PassResources r;
  r.set("LatticeParams", uniform.whole())
      .set("LatticeHashKeys", hash_keys.whole())
      .set("LatticeHashValues", hash_values.whole())
      .set("features", feature_texels.binding())
      .set("Groups", group_buffer.whole())
      .set("SliceIndex0", slice_index_[0].whole())
      .set("SliceIndex1", slice_index_[1].whole())
      .set("SliceWeight0", slice_weight_[0].whole())
      .set("SliceWeight1", slice_weight_[1].whole())
      .set("SelfWeight", self_weight_.whole())
      .set("LatticeKeys", lattice_keys.whole())
      .set("Counters", counters.whole())
      .set("Counts", counts.whole());
  rec.dispatch(pipelines_.get(crf_passes::kLatticeEmbed, {{0, d}, {1, groups.empty() ? 0u : 1u}}), r,
               crf_passes::GainPush{gain}, per_point);
  rec.barrier();
  rec.mark("crf lattice resolve");
  rec.dispatch(pipelines_.get(crf_passes::kLatticeResolve, dim_constant), r, per_point);
  rec.host_barrier();
  rec.submit_and_wait();
  vk::add_stage_times(stats_.gpu_stages, rec.stage_times());
  counters.invalidate();
  const uint32_t numbered = counters.data<uint32_t>()[0], failed = counters.data<uint32_t>()[1];
  if (failed > 0 || numbered > max_lattice) return false;
  const uint32_t L = numbered;
  stats_.lattice_points = L;

  // The lists' offsets: an exclusive scan of the counts on the host.
  std::vector<uint32_t> sizes(L), offsets(size_t(L) + 1);
  vk::download(context_, counts, sizes.data(), uint64_t(L) * 4);
  uint64_t total = 0;
  stats_.longest_list = 0;
  for (uint32_t l = 0; l < L; ++l) {
    offsets[l] = uint32_t(total);
    total += sizes[l];
    stats_.longest_list = std::max(stats_.longest_list, sizes[l]);
  }
  offsets[L] = uint32_t(total);
  if (stats_.longest_list > kMaxListLength) {
    throw std::invalid_argument("the CRF lattice has " + std::to_string(stats_.longest_list) +
                                " points on one lattice point (at most " + std::to_string(kMaxListLength) +
                                "): are many vertices at one place?");
  }
  offsets_ = device_buffer(context_, offsets.size() * 4, "lattice list offsets");
  vk::upload(context_, offsets_, offsets.data(), offsets.size() * 4);
  const std::vector<uint32_t> order = splat_order(sizes);
  splat_order_ = device_buffer(context_, uint64_t(L) * 4, "lattice splat order");
  vk::upload(context_, splat_order_, order.data(), uint64_t(L) * 4);
  splat_list_ = device_buffer(context_, std::max<uint64_t>(total, 1) * 8, "lattice splat lists");
  neighbors_.clear();
  for (uint32_t j = 0; j <= d; ++j) neighbors_.push_back(device_buffer(context_, uint64_t(L) * 8, "lattice neighbours"));

  rec.begin();
  rec.mark("crf lattice fill");
  rec.fill(counts, 0u);
  rec.barrier();
  // The lists window by window of lattice points, each window's lists
  // within one binding (starting on a 256-byte boundary, the largest
  // storage-buffer offset alignment a device may ask for). Every lattice
  // point is in one window, so each list entry is written once.
  const uint64_t window_entries = list_window_bytes_ / 8;
  constexpr uint32_t kEntryAlignment = 256 / 8;
  stats_.list_windows = 0;
  for (uint32_t l0 = 0; l0 < L;) {
    const uint32_t base = offsets[l0] / kEntryAlignment * kEntryAlignment;
    uint32_t l1 = l0;
    while (l1 < L && offsets[l1 + 1] - base <= window_entries) ++l1;
    if (l1 == l0) throw std::logic_error("lattice fill: a splat list larger than one binding window");
    const uint64_t entries = offsets[l1] - base;
    r.set("Offsets", offsets_.whole())
        .set("Cursors", counts.whole())
        .set("SplatList", splat_list_.range(uint64_t(base) * 8, std::max<uint64_t>(entries, 1) * 8));
    rec.dispatch(pipelines_.get(crf_passes::kLatticeFill, dim_constant), r, crf_passes::FillPush{l0, l1, base},
                 per_point);
    ++stats_.list_windows;
    l0 = l1;
  }
  rec.mark("crf lattice neighbors");
  const vk::TexelView key_texels(context_, hash_keys, VK_FORMAT_R32G32_UINT, 8);
  const vk::TexelView value_texels(context_, hash_values, VK_FORMAT_R32_UINT, 4);
  const vk::TexelView lattice_key_texels(context_, lattice_keys, VK_FORMAT_R32G32_UINT, 8);
  for (uint32_t j = 0; j <= d; ++j) rec.fill(neighbors_[j], 0xFFFFFFFFu);  // LATTICE_NONE
  rec.barrier();
  for (uint32_t j = 0; j <= d; ++j) {
    r.set("hash_key_texels", key_texels.binding())
        .set("hash_value_texels", value_texels.binding())
        .set("lattice_keys", lattice_key_texels.binding())
        .set("Neighbors", neighbors_[j].whole());
    rec.dispatch(pipelines_.get(crf_passes::kLatticeNeighbors, dim_constant), r, crf_passes::NeighborPush{L, j},
                 vk::grid_for(context_, std::max(L, 1u), 64));
  }
  rec.mark("crf lattice targets");
  if (targets) {
    vk::Buffer table = device_buffer(context_, targets->table.size() * 4, "lattice target table");
    vk::upload(context_, table, targets->table.data(), targets->table.size() * 4);
    target_weight_ = device_buffer(context_, uint64_t(n) * 16, "lattice target weights");
    vk::upload(context_, target_weight_, targets->point_weights.data(), targets->point_weights.size() * 4);
    for (uint32_t t = 1; t < targets_; ++t) {
      target_index_[t - 1] = device_buffer(context_, uint64_t(n) * 16, "lattice target index");
      r.set("LatticeKeys", lattice_keys.whole())
          .set("Targets", table.whole())
          .set("TargetIndex", target_index_[t - 1].whole());
      rec.dispatch(pipelines_.get(crf_passes::kLatticeTargets, dim_constant), r, crf_passes::TargetPush{t}, per_point);
    }
    rec.host_barrier();
    rec.submit_and_wait();  // before `table` goes out of scope
  } else {
    rec.host_barrier();
    rec.submit_and_wait();
  }
  vk::add_stage_times(stats_.gpu_stages, rec.stage_times());

  const VkFormat u1 = VK_FORMAT_R32_UINT, u2 = VK_FORMAT_R32G32_UINT, u4 = VK_FORMAT_R32G32B32A32_UINT;
  const VkFormat f1 = VK_FORMAT_R32_SFLOAT, f4 = VK_FORMAT_R32G32B32A32_SFLOAT;
  FilterInputs& in = inputs_;
  for (int k = 0; k < 2; ++k) {
    in.slice_index[k] = texels(slice_index_[k], u4, 16);
    in.slice_weight[k] = texels(slice_weight_[k], f4, 16);
  }
  in.self_weight = texels(self_weight_, f1, 4);
  for (uint32_t t = 0; t < 3; ++t) in.target_index[t] = texels(target_index_[t].valid() ? target_index_[t] : placeholder_, u4, 16);
  in.target_weight = texels(target_weight_.valid() ? target_weight_ : placeholder_, f4, 16);
  in.offsets = texels(offsets_, u1, 4);
  in.splat_order = texels(splat_order_, u1, 4);
  in.splat_list = texels(splat_list_, u2, 8);
  in.neighbors.clear();
  for (const vk::Buffer& b : neighbors_) in.neighbors.push_back(texels(b, u2, 8));
  return true;
}

vk::BufferRange GpuLattice::texels(const vk::Buffer& buffer, VkFormat format, uint32_t texel_bytes) {
  views_.emplace_back(context_, buffer, format, texel_bytes);
  return views_.back().binding();
}

void GpuLattice::record_filter(vk::CommandRecorder& rec, const ChannelPairs& values, const ChannelGroups& messages,
                               uint32_t first, uint32_t count, float kernel_weight, bool accumulate,
                               const LatticeScratch& scratch, const SliceLogits* logits) const {
  const uint32_t chunk = values.groups_per_chunk;
  if (count < 1 || chunk < 1 || count > chunk || first % chunk != 0 || first / chunk >= values.texels.size() ||
      first + count > messages.buffers.size()) {
    throw std::invalid_argument("record_filter: bad channel groups");
  }
  if (scratch.buffers.size() < 2 || count > scratch.groups ||
      scratch.buffers[0].size() < uint64_t(stats_.lattice_points) * pair_bytes_per_point(count)) {
    throw std::invalid_argument("record_filter: lattice scratch too small");
  }
  const uint32_t L = stats_.lattice_points;
  auto group_ranges = [&](const ChannelGroups& g) {
    std::vector<vk::BufferRange> r;
    for (uint32_t i = 0; i < kGroupsPerPass; ++i) r.push_back(g.buffers[first + std::min(i, count - 1)]->whole());
    return r;
  };
  const std::vector<vk::SpecializationConstant> groups{{1, count}};

  // The splat and the blur write lattice values window by window of
  // lattice points (each window one binding, 4 KiB-aligned: whole windows
  // of 256 points) and read them through the whole buffer's texel view.
  using crf_passes::WindowPush;
  const uint64_t point_bytes = pair_bytes_per_point(count);
  auto for_each_window = [&](const vk::Buffer& out, auto&& dispatch) {
    const uint32_t points = std::max(L, 1u);
    for (uint32_t l0 = 0; l0 < points; l0 += scratch.window_points) {
      const uint32_t n = std::min(scratch.window_points, points - l0);
      const uint64_t offset = uint64_t(l0) * point_bytes;
      const vk::BufferRange window = out.range(offset, std::min(uint64_t(n) * point_bytes, out.size() - offset));
      dispatch(window, WindowPush{std::min(l0 + n, L), l0}, vk::grid_for(context_, n, 64));
    }
  };
  // Splat into scratch 0.
  rec.mark("crf splat");
  const vk::BufferRange value_pairs = values.texels[first / chunk].binding();
  for_each_window(scratch.buffers[0], [&](const vk::BufferRange& window, const WindowPush& push, const vk::Grid& grid) {
    vk::PassResources r;
    r.set("offsets", inputs_.offsets)
        .set("splat_list", inputs_.splat_list)
        .set("q", value_pairs)
        .set("Lattice", window)
        .set("order", inputs_.splat_order);
    rec.dispatch(pipelines_.get(crf_passes::kLatticeSplat, groups), r, push, grid);
  });
  rec.barrier();
  // Blur, ping-pong between scratch 0 and 1.
  rec.mark("crf blur");
  uint32_t from = 0;
  for (uint32_t j = 0; j <= dims_; ++j) {
    for_each_window(scratch.buffers[1 - from], [&](const vk::BufferRange& window, const WindowPush& push,
                                                   const vk::Grid& grid) {
      vk::PassResources r;
      r.set("neighbors", inputs_.neighbors[j]).set("a", scratch.texels[from].binding()).set("Output", window);
      rec.dispatch(pipelines_.get(crf_passes::kLatticeBlur, groups), r, push, grid);
    });
    rec.barrier();
    from = 1 - from;
  }
  // Slice.
  rec.mark("crf slice");
  const FilterInputs& in = inputs_;
  vk::PassResources s;
  s.set("slice_index0", in.slice_index[0])
      .set("slice_index1", in.slice_index[1])
      .set("slice_weight0", in.slice_weight[0])
      .set("slice_weight1", in.slice_weight[1])
      .set("target_index1", in.target_index[0])
      .set("target_index2", in.target_index[1])
      .set("target_index3", in.target_index[2])
      .set("target_weight", in.target_weight)
      .set("self_weight", in.self_weight)
      .set("v", scratch.texels[from].binding())
      .set("q", value_pairs);
  crf_passes::set_channel_groups(s, "Messages", group_ranges(messages));
  if (logits) {
    crf_passes::set_channel_groups(s, "Unary", group_ranges(*logits->unary));
    s.set("Softmax", logits->softmax->whole());
  } else {
    // Bound but not read (LOGITS off).
    const std::vector<vk::BufferRange> unused(kGroupsPerPass, placeholder_.whole());
    crf_passes::set_channel_groups(s, "Unary", unused);
    s.set("Softmax", placeholder_.whole());
  }
  // The blur is halved against the CPU twin's [1/2 1 1/2], d + 1 times.
  const float gain = lattice_gain(dims_) * float(1u << (dims_ + 1));
  rec.dispatch(pipelines_.get(crf_passes::kLatticeSlice, {{0, dims_},
                                                          {1, count},
                                                          {2, targets_},
                                                          {3, accumulate ? 1u : 0u},
                                                          {4, logits ? 1u : 0u},
                                                          {5, first == 0 ? 1u : 0u}}),
               s, crf_passes::SlicePush{points_, kernel_weight, gain}, vk::grid_for(context_, points_, 64));
}

std::vector<float> GpuLattice::filter(std::span<const float> values, uint32_t channels, uint64_t window_bytes) {
  if (channels == 0 || values.size() != size_t(points_) * channels) throw std::invalid_argument("filter: values are not N x channels");
  const uint32_t G = (channels + 3) / 4;
  std::vector<vk::Buffer> in, out;
  ChannelGroups vin, vout;
  std::vector<float> packed(size_t(points_) * 4);
  for (uint32_t g = 0; g < G; ++g) {
    std::fill(packed.begin(), packed.end(), 0.0f);
    for (uint32_t p = 0; p < points_; ++p) {
      for (uint32_t c = 0; c < 4 && 4 * g + c < channels; ++c) packed[4 * p + c] = values[size_t(p) * channels + 4 * g + c];
    }
    in.push_back(device_buffer(context_, packed.size() * 4, "filter input"));
    vk::upload(context_, in.back(), packed.data(), packed.size() * 4);
    out.push_back(device_buffer(context_, packed.size() * 4, "filter output"));
  }
  for (uint32_t g = 0; g < G; ++g) {
    vin.buffers.push_back(&in[g]);
    vout.buffers.push_back(&out[g]);
  }
  const uint32_t chunk = filter_pass_groups(points_, context_.limits().max_storage_buffer_range);
  const ChannelPairs pairs = make_channel_pairs(context_, points_, G, chunk);
  const LatticeScratch scratch = make_lattice_scratch(context_, stats_.lattice_points, chunk, window_bytes);
  vk::CommandRecorder rec(context_);
  rec.begin();
  record_pack_pairs(rec, pipelines_, vin, pairs, points_);
  rec.barrier();
  for (uint32_t g = 0; g < G; g += chunk) {
    record_filter(rec, pairs, vout, g, std::min(chunk, G - g), 1.0f, false, scratch);
    rec.barrier();
  }
  rec.host_barrier();
  rec.submit_and_wait();
  std::vector<float> result(values.size());
  for (uint32_t g = 0; g < G; ++g) {
    vk::download(context_, out[g], packed.data(), packed.size() * 4);
    for (uint32_t p = 0; p < points_; ++p) {
      for (uint32_t c = 0; c < 4 && 4 * g + c < channels; ++c) result[size_t(p) * channels + 4 * g + c] = packed[4 * p + c];
    }
  }
  return result;
}

}  // namespace semfuse::engine
