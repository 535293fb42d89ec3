#pragma once
// A permutohedral lattice built on the GPU (Adams, Baek and Davis 2010) and
// the Gaussian filter it gives: for points with d-dimensional features in
// kernel units (3 <= d <= 7), sum_{j != i} k(i, j) v_j with
// k = exp(-|f_i - f_j|^2 / 2), in time linear in the points.
//
// Build (once per kernel, shaders/crf/lattice_*.comp): every point's
// enclosing simplex goes into a GPU hash of 64-bit lattice keys (the
// engine's lock-free scheme), the d + 1 vertices numbered as they are
// created; each lattice point gets a splat list (count, host scan, fill),
// and its 2 (d + 1) blur neighbours. Grouped lattices (the semantic kernel)
// put a group id in the key: groups never mix in the blur, and a point can
// slice other groups' filters at its own position (up to four targets).
//
// Filter (per channel chunk of up to 6 vec4 groups, 24 classes, recorded
// into a caller's command buffer): splat (a gather over the lists in fixed
// point, so the result does not depend on the order atomics filled them),
// d + 1 blur passes, slice into the caller's message buffers.
//
// Per-point values are vec4 channel groups, one buffer per group (N x 16
// bytes each), which the splat gathers as float16 pairs (N x 48 bytes per
// chunk of 24 channels); lattice values are float16 pairs too (L x 48
// bytes), a point's pairs side by side: lavapipe pays per access, and 8
// channels an access halve the accesses; float16's 11 bits are far below
// the lattice's own approximation error. Every read from an array the pass
// does not write is a texel fetch, faster on lavapipe. Each buffer is one
// binding: past maxStorageBufferRange / 48 points (2.8 million on
// lavapipe's 128 MiB) the filter takes 16 or 8 channels a pass instead
// (filter_pass_groups), up to 8.4 million. Lattice values are written
// window by window of lattice points and read through one texel view
// (LatticeScratch), up to maxTexelBufferElements texels. The splat lists, N (d +
// 1) entries of 8 bytes, are one buffer the splat reads through one texel
// view (up to maxTexelBufferElements entries) and the fill writes window
// by window of lattice points, each window's lists within one binding. The
// hash stays below 2^24 entries; a scene whose features need more than 63
// key bits is refused with a message.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/crf/crf_pipelines.h"
#include "engine/vk/buffer.h"
#include "engine/vk/commands.h"

namespace semfuse::engine {

// Slicing into other groups: per group, up to four target groups (the own
// group first) and per point the four weights T(own, target).
struct LatticeTargets {
  uint32_t count = 0;                 // targets per group, 1 .. 4
  std::vector<uint32_t> table;        // group_count x 4, 0xFFFFFFFF = none
  std::vector<float> point_weights;   // N x 4
};

struct LatticeBuildStats {
  uint32_t lattice_points = 0;
  uint32_t hash_capacity = 0;
  uint32_t rebuilds = 0;              // builds repeated with a larger hash
  uint32_t longest_list = 0;
  uint32_t list_windows = 0;          // fill dispatches, one per binding window of the splat lists
  double host_ms = 0.0;
  std::vector<vk::StageTime> gpu_stages;
};

// Channel groups (vec4s) one filter dispatch covers at most
// (shaders/crf/groups.glsl declares this many bindings).
constexpr uint32_t kGroupsPerPass = 6;
// Bytes of one point's (or lattice point's) float16 pairs in a filter pass
// of `groups` channel groups, two to a uvec4.
constexpr uint64_t pair_bytes_per_point(uint32_t groups) { return uint64_t(groups + 1) / 2 * 16; }
// The channel groups a filter pass takes for `points` vertices: 6 (24
// classes) where one binding of `max_binding_bytes` holds their marginals'
// float16 pairs (2.8 million vertices on lavapipe's 128 MiB), else 4 or 2,
// the marginals then in narrower chunks. Throws std::invalid_argument when
// even 2 do not fit.
uint32_t filter_pass_groups(uint64_t points, uint64_t max_binding_bytes);

// Lattice-value scratch for record_filter: two buffers (the blur's ping and
// pong) of lattice points x pair_bytes_per_point(groups), a lattice point's
// float16 pairs side by side, so that a gather of a point touches one place;
// each also seen as uvec4 texels, which the blur and the slice fetch. The
// passes read a buffer through its one texel view, which may address more
// than one storage binding, and write it window by window of
// `window_points` lattice points, each window one binding: a real mesh's
// smoothness lattice (2-3 lattice points per vertex) passes 128 MiB at
// about a million vertices.
struct LatticeScratch {
  std::vector<vk::Buffer> buffers;
  std::vector<vk::TexelView> texels;
  uint32_t groups = 0;         // channel groups a pass may take
  uint32_t window_points = 0;  // lattice points a pass writes through one binding
};

// vec4 buffers of channel groups: `buffers[g]` holds channel group g of
// every point.
struct ChannelGroups {
  std::vector<const vk::Buffer*> buffers;
};

// The same channels as float16 pairs, the form a filter reads its values in
// (the splat gathers them, 8 channels a fetch): per chunk of
// `groups_per_chunk` groups (a filter pass's), one buffer of points x (up to
// 3 pairs) x 16 bytes, a point's pairs side by side (pair_texel order), and
// its uvec4 texel view.
struct ChannelPairs {
  std::vector<vk::Buffer> buffers;
  std::vector<vk::TexelView> texels;
  uint32_t groups_per_chunk = 0;
};
ChannelPairs make_channel_pairs(vk::Context& context, uint32_t points, uint32_t groups, uint32_t groups_per_chunk);

// Records the float16 pairs of every group of `values` (points entries
// each) into `pairs` (make_channel_pairs for as many groups).
void record_pack_pairs(vk::CommandRecorder& rec, CrfPipelines& pipelines, const ChannelGroups& values,
                       const ChannelPairs& pairs, uint32_t points);

// What the last kernel of a mean-field iteration also does in its slice:
// turn the messages into the logits -U + M and fold them into the running
// softmax state (N x vec2: largest logit, sum of exp(logit - largest)).
struct SliceLogits {
  const ChannelGroups* unary = nullptr;
  const vk::Buffer* softmax = nullptr;
};

class GpuLattice {
 public:
  // `features`: N x dims; `groups`: N entries below group_count (or empty);
  // `targets`: with groups, whom each group's points slice.
  // `list_window_bytes`: the most bytes of splat lists the fill writes
  // through one binding (0: maxStorageBufferRange); tests make it small.
  GpuLattice(vk::Context& context, CrfPipelines& pipelines, std::span<const float> features, uint32_t dims,
             std::span<const uint32_t> groups = {}, uint32_t group_count = 1, const LatticeTargets* targets = nullptr,
             uint64_t list_window_bytes = 0);

  uint32_t dims() const { return dims_; }
  uint32_t points() const { return points_; }
  uint32_t lattice_points() const { return stats_.lattice_points; }
  const LatticeBuildStats& build_stats() const { return stats_; }

  // Records messages[g] (+)= w * (filter of values[g] without the self
  // term) for the chunk of groups [first, first + count), first a multiple
  // of values.groups_per_chunk and count at most that, then with `logits`
  // messages[g] -= unary[g] and the softmax state updated. `scratch` holds
  // at least lattice_points() values of as many groups (make_lattice_scratch).
  void record_filter(vk::CommandRecorder& rec, const ChannelPairs& values, const ChannelGroups& messages,
                     uint32_t first, uint32_t count, float kernel_weight, bool accumulate,
                     const LatticeScratch& scratch, const SliceLogits* logits = nullptr) const;

  // Test and tool helper: the filter of `values` (N x channels, host) without
  // the self term, through the GPU (`window_bytes`: as make_lattice_scratch).
  std::vector<float> filter(std::span<const float> values, uint32_t channels, uint64_t window_bytes = 0);

 private:
  bool build(std::span<const float> features, std::span<const uint32_t> groups, uint32_t group_count,
             const LatticeTargets* targets, uint32_t capacity);

  vk::Context& context_;
  CrfPipelines& pipelines_;
  uint32_t dims_ = 0;
  uint32_t points_ = 0;
  uint32_t targets_ = 0;  // 0: an ordinary kernel
  uint64_t list_window_bytes_ = 0;
  LatticeBuildStats stats_;
  // A texel view of `buffer`, kept in views_ (declared after the buffers,
  // so destroyed first), as a binding.
  vk::BufferRange texels(const vk::Buffer& buffer, VkFormat format, uint32_t texel_bytes);

  vk::Buffer slice_index_[2], slice_weight_[2], self_weight_;
  vk::Buffer target_index_[3], target_weight_;
  vk::Buffer offsets_, splat_list_, splat_order_;
  std::vector<vk::Buffer> neighbors_;  // one per direction
  vk::Buffer placeholder_;
  // The filter's inputs as texels: lavapipe fetches texels faster than it
  // loads from storage buffers, scattered or not.
  std::vector<vk::TexelView> views_;
  struct FilterInputs {
    vk::BufferRange slice_index[2], slice_weight[2], self_weight;
    vk::BufferRange target_index[3], target_weight;
    vk::BufferRange offsets, splat_list, splat_order;
    std::vector<vk::BufferRange> neighbors;
  } inputs_;
};

// `window_bytes`: the most bytes a pass writes through one binding (0:
// maxStorageBufferRange); tests make it small.
LatticeScratch make_lattice_scratch(vk::Context& context, uint32_t lattice_points, uint32_t groups,
                                    uint64_t window_bytes = 0);

}  // namespace semfuse::engine
