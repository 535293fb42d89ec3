#include "engine/crf/dense_crf.h"

#include <algorithm>
#include <functional>
#include <memory>
#include <stdexcept>

#include "engine/crf/crf_passes.h"
#include "engine/crf/gpu_lattice.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

constexpr uint32_t kNone = 0xFFFFFFFFu;
// Unary of a padding channel: exp(-U) is 0, so it never takes mass.
constexpr float kPaddingUnary = 1e30f;

// N x C host values as ceil(C / 4) vec4 arrays.
std::vector<vk::Buffer> upload_groups(vk::Context& context, const std::vector<float>& values, uint32_t n, uint32_t C,
                                      float padding, const char* name) {
  std::vector<vk::Buffer> out;
  std::vector<float> packed(size_t(n) * 4);
  for (uint32_t g = 0; g < (C + 3) / 4; ++g) {
    for (uint32_t p = 0; p < n; ++p) {
      for (uint32_t c = 0; c < 4; ++c) {
        const uint32_t k = 4 * g + c;
        packed[4 * size_t(p) + c] = k < C ? values[size_t(p) * C + k] : padding;
      }
    }
    out.emplace_back(context, packed.size() * 4, vk::MemoryUse::Device, name);
    vk::upload(context, out.back(), packed.data(), packed.size() * 4);
  }
  return out;
}

// The semantic kernel's factored form (DESIGN.md): for each argmax group a,
// the groups b its spatial filter reaches (at most 4), and each point's
// table weights T(a, b) toward them.
LatticeTargets semantic_targets(const CrfModel& model) {
  const uint32_t n = model.vertex_count, groups = model.class_count + 1;
  LatticeTargets targets;
  for (const auto& t : model.semantic_targets) targets.count = std::max<uint32_t>(targets.count, uint32_t(t.size()));
  targets.count = std::max(targets.count, 1u);
  targets.table.assign(size_t(groups) * 4, kNone);
  for (uint32_t a = 0; a < groups; ++a) {
    for (size_t t = 0; t < model.semantic_targets[a].size(); ++t) targets.table[a * 4 + t] = model.semantic_targets[a][t];
  }
  targets.point_weights.assign(size_t(n) * 4, 0.0f);
  for (uint32_t p = 0; p < n; ++p) {
    const uint32_t a = model.group[p];
    for (size_t t = 0; t < model.semantic_targets[a].size(); ++t) {
      targets.point_weights[4 * size_t(p) + t] = model.semantic_table[size_t(a) * groups + model.semantic_targets[a][t]];
    }
  }
  return targets;
}

ChannelGroups view(const std::vector<vk::Buffer>& b) {
  ChannelGroups g;
  for (const auto& x : b) g.buffers.push_back(&x);
  return g;
}

}  // namespace

uint64_t crf_host_bytes(uint64_t vertices, uint32_t classes) {
  // Two N x C arrays at once (the confidences and the unary while the model
  // is built, the unary and the marginals at the end), 80 bytes a vertex of
  // features, groups and packing, and 12 bytes for each of up to 6 lattice
  // points a vertex while a lattice is built.
  return vertices * (8 * uint64_t(classes) + 80 + 12 * 6);
}

DenseCrf::DenseCrf(vk::Context& context) : context_(context), pipelines_(context) {}

std::vector<float> DenseCrf::infer(const CrfModel& model, CrfStats* stats_out) {
  const Stopwatch clock;
  CrfStats stats;
  const uint32_t n = model.vertex_count, C = model.class_count, G = (C + 3) / 4;
  stats.vertices = n;
  stats.classes = C;
  stats.iterations = model.iterations;
  stats.floor = model.floor;
  if (n == 0) {
    if (stats_out) *stats_out = stats;
    return {};
  }
  // The largest per-vertex array: a chunk's marginals as float16 pairs, at
  // least one pair (filter_pass_groups narrows the chunks when needed).
  const uint64_t max_binding = context_.limits().max_storage_buffer_range;
  if (uint64_t(n) * pair_bytes_per_point(1) > max_binding) {
    throw std::invalid_argument("the CRF takes at most " + std::to_string(max_binding / pair_bytes_per_point(1)) +
                                " vertices on this device");
  }

  // The lattices, one per kernel with a weight, each built as one step.
  struct Kernel {
    std::unique_ptr<GpuLattice> lattice;
    float weight;
  };
  std::vector<Kernel> kernels;
  std::vector<std::function<void()>> builds;
  if (model.w_a > 0) {
    builds.push_back([&] {
      kernels.push_back({std::make_unique<GpuLattice>(context_, pipelines_, model.appearance, 6), model.w_a});
      stats.appearance_lattice_points = kernels.back().lattice->lattice_points();
    });
  }
  if (model.w_n > 0) {
    builds.push_back([&] {
      kernels.push_back({std::make_unique<GpuLattice>(context_, pipelines_, model.smoothness, 6), model.w_n});
      stats.smoothness_lattice_points = kernels.back().lattice->lattice_points();
    });
  }
  if (model.w_s > 0) {
    builds.push_back([&] {
      const LatticeTargets targets = semantic_targets(model);
      kernels.push_back(
          {std::make_unique<GpuLattice>(context_, pipelines_, model.spatial, 3, model.group, C + 1, &targets), model.w_s});
      stats.semantic_lattice_points = kernels.back().lattice->lattice_points();
    });
  }
  // Steps: one a lattice build, one a mean-field iteration.
  const uint32_t steps = uint32_t(builds.size()) + model.iterations;
  uint32_t steps_done = 0;
  auto step_done = [&] { return !progress_ || progress_(++steps_done, steps); };
  auto stopped = [&] {
    stats.interrupted = true;
    stats.total_ms = clock.elapsed_ms();
    if (stats_out) *stats_out = stats;
    return std::vector<float>{};
  };
  if (progress_ && !progress_(0, steps)) return stopped();
  const Stopwatch build_clock;
  for (const auto& build : builds) {
    build();
    if (!step_done()) return stopped();
  }
  uint32_t max_lattice = 1;
  for (const auto& k : kernels) {
    max_lattice = std::max(max_lattice, k.lattice->lattice_points());
    stats.lattice_rebuilds += k.lattice->build_stats().rebuilds;
    vk::add_stage_times(stats.gpu_stages, k.lattice->build_stats().gpu_stages);
  }
  stats.build_ms = build_clock.elapsed_ms();

  const Stopwatch inference_clock;
  const std::vector<vk::Buffer> unary = upload_groups(context_, model.unary, n, C, kPaddingUnary, "crf unary");
  // The messages, then the logits; after the last iteration the float
  // marginals, which the normalisation writes over each point's logits.
  std::vector<vk::Buffer> messages;
  for (uint32_t g = 0; g < G; ++g) messages.emplace_back(context_, uint64_t(n) * 16, vk::MemoryUse::Device, "crf messages");
  vk::Buffer softmax(context_, uint64_t(n) * 8, vk::MemoryUse::Device, "crf softmax state");
  // What the normalisation reads, as texels (faster to fetch on lavapipe).
  std::vector<vk::TexelView> message_texels;
  for (const auto& b : messages) message_texels.emplace_back(context_, b, VK_FORMAT_R32G32B32A32_SFLOAT, 16);
  const vk::TexelView softmax_texels(context_, softmax, VK_FORMAT_R32G32_SFLOAT, 8);
  // Channel groups a filter pass takes: 6 (24 classes) unless the mesh is
  // too large for that in one binding.
  const uint32_t pass_groups = std::min({filter_pass_groups(n, max_binding), max_pass_groups_, std::max(G, 1u)});
  stats.pass_groups = pass_groups;
  const LatticeScratch scratch = make_lattice_scratch(context_, max_lattice, pass_groups);
  const ChannelPairs marginal_pairs = make_channel_pairs(context_, n, G, pass_groups);
  const ChannelGroups m = view(messages), u = view(unary);
  const SliceLogits logits{&u, &softmax};

  auto groups_of = [](const std::vector<vk::Buffer>& b, uint32_t first, uint32_t count) {
    std::vector<vk::BufferRange> r;
    for (uint32_t i = 0; i < kGroupsPerPass; ++i) r.push_back(b[first + std::min(i, count - 1)].whole());
    return r;
  };
  const vk::Grid per_point = vk::grid_for(context_, n, 64);
  // Timestamp marks: per iteration, each kernel's splat, blur and slice per
  // channel chunk, and the update.
  const uint32_t chunks = (G + pass_groups - 1) / pass_groups;
  vk::CommandRecorder rec(context_, (3 * uint32_t(kernels.size()) * chunks + 2) * model.iterations + 8);
  // The logits of the unary alone: -U.
  auto record_unary_logits = [&] {
    for (uint32_t g = 0; g < G; g += pass_groups) {
      const uint32_t count = std::min(pass_groups, G - g);
      vk::PassResources r;
      crf_passes::set_channel_groups(r, "Unary", groups_of(unary, g, count));
      crf_passes::set_channel_groups(r, "Logits", groups_of(messages, g, count));
      r.set("Softmax", softmax.whole());
      rec.dispatch(pipelines_.get(crf_passes::kMeanFieldLogits, {{1, count}, {2, g == 0 ? 1u : 0u}}), r,
                   crf_passes::PointsPush{n}, per_point);
      rec.barrier();
    }
  };
  // The marginals from the logits, as float16 pairs for the splats and
  // slices, and as floats when `floats` (the result, in place of the
  // logits: each invocation reads its point's before writing them).
  auto record_marginals = [&](bool floats) {
    for (uint32_t g = 0; g < G; g += pass_groups) {
      const uint32_t count = std::min(pass_groups, G - g);
      // The logits as texels (m0 .. m5), the marginals written over them.
      vk::PassResources r;
      for (uint32_t i = 0; i < kGroupsPerPass; ++i) {
        const char name[] = {'m', char('0' + i), '\0'};
        r.set(name, message_texels[g + std::min(i, count - 1)].binding());
      }
      crf_passes::set_channel_groups(r, "Marginals", groups_of(messages, g, count));
      r.set("state", softmax_texels.binding()).set("Pairs", marginal_pairs.buffers[g / pass_groups].whole());
      rec.dispatch(pipelines_.get(crf_passes::kMeanFieldNormalize, {{1, count}, {2, floats ? 1u : 0u}}), r,
                   crf_passes::PointsPush{n}, per_point);
    }
    rec.barrier();
  };
  // One submission an iteration; each ends with a barrier, which orders it
  // before the next one's commands, and the last with the host's.
  auto submit = [&](bool last) {
    if (last) rec.host_barrier();
    rec.submit_and_wait();
    vk::add_stage_times(stats.gpu_stages, rec.stage_times());
  };
  rec.begin();
  rec.mark("crf update");
  // Q_0 = softmax(-U), on the device.
  record_unary_logits();
  record_marginals(model.iterations == 0);
  if (model.iterations == 0) submit(true);
  for (uint32_t it = 0; it < model.iterations; ++it) {
    if (it > 0) rec.begin();
    // The kernels' messages; the last kernel's slice also makes them the
    // logits and builds the softmax state.
    for (size_t k = 0; k < kernels.size(); ++k) {
      const bool last = k + 1 == kernels.size();
      for (uint32_t g = 0; g < G; g += pass_groups) {
        kernels[k].lattice->record_filter(rec, marginal_pairs, m, g, std::min(pass_groups, G - g), kernels[k].weight, k > 0,
                                          scratch, last ? &logits : nullptr);
        rec.barrier();
      }
    }
    rec.mark("crf update");
    if (kernels.empty()) record_unary_logits();
    const bool last = it + 1 == model.iterations;
    record_marginals(last);
    submit(last);
    if (!step_done()) return stopped();
  }

  std::vector<float> result(size_t(n) * C), packed(size_t(n) * 4);
  for (uint32_t g = 0; g < G; ++g) {
    vk::download(context_, messages[g], packed.data(), packed.size() * 4);
    for (uint32_t p = 0; p < n; ++p) {
      for (uint32_t c = 0; c < 4 && 4 * g + c < C; ++c) result[size_t(p) * C + 4 * g + c] = packed[4 * size_t(p) + c];
    }
  }
  stats.inference_ms = inference_clock.elapsed_ms();
  stats.total_ms = clock.elapsed_ms();
  if (stats_out) *stats_out = stats;
  return result;
}

void DenseCrf::limit_pass_groups(uint32_t groups) {
  if (groups < 1 || groups > kGroupsPerPass) {
    throw std::invalid_argument("CRF filter passes take 1 .. " + std::to_string(kGroupsPerPass) + " channel groups");
  }
  max_pass_groups_ = groups;
}

CrfStats DenseCrf::refine(TriangleMesh& mesh, const CrfParams& params) {
  const Stopwatch clock;
  const CrfModel model = build_crf_model(mesh, params);
  const double model_ms = clock.elapsed_ms();
  CrfStats stats;
  std::vector<float> marginals = infer(model, &stats);
  if (!stats.interrupted) mesh.class_confidences = std::move(marginals);
  stats.model_ms = model_ms;
  stats.total_ms = clock.elapsed_ms();
  return stats;
}

}  // namespace semfuse::engine
