#pragma once
// Mean-field inference of the fully connected CRF over mesh vertices on the
// GPU (seed 002, eq. 5-11; Kraehenbuehl and Koltun 2011). Per iteration,
// for every kernel (appearance and smoothness on 6-D lattices, the factored
// semantic kernel on one 3-D lattice grouped by argmax class), filter the
// marginals Q with the lattice into the messages M (Potts compatibility:
// a kernel's message for label l is w_k sum_{j != i} k(i, j) Q_j(l)), then
// Q <- softmax(-U + M). Everything stays on the device between the first
// upload and the last download: one submission an iteration, so progress
// can be reported and an interruption honoured between iterations.
//
// Memory: per vertex 2 x 16 bytes x ceil(C / 4) (unary; messages, then
// logits, then the final marginals) and 8 bytes per 4 classes of float16
// marginal pairs, plus each
// lattice's per-point tables; per lattice point 2 x 48 bytes of scratch
// (channel chunks of 24 classes; 16 or 8 for meshes whose marginals are too
// large for that) and its lists and neighbours; every array one binding
// within maxStorageBufferRange or written window by window and read
// through one texel view (gpu_lattice.h).

#include <cstdint>
#include <functional>
#include <vector>

#include "engine/crf/crf_model.h"
#include "engine/crf/crf_pipelines.h"
#include "engine/crf/gpu_lattice.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/vk/commands.h"

namespace semfuse::engine {

struct CrfStats {
  uint32_t vertices = 0;
  uint32_t classes = 0;
  uint32_t iterations = 0;
  uint32_t appearance_lattice_points = 0;
  uint32_t smoothness_lattice_points = 0;
  uint32_t semantic_lattice_points = 0;
  uint32_t lattice_rebuilds = 0;
  uint32_t pass_groups = 0;   // channel groups (of 4 classes) per filter pass
  bool interrupted = false;   // the progress callback asked to stop
  double model_ms = 0.0;      // unary, floor prior, features (host)
  double build_ms = 0.0;      // the three lattices
  double inference_ms = 0.0;  // upload, every iteration, download
  double total_ms = 0.0;
  std::vector<vk::StageTime> gpu_stages;
  FloorPriorResult floor;
  uint64_t lattice_points() const {
    return uint64_t(appearance_lattice_points) + smoothness_lattice_points + semantic_lattice_points;
  }
};

// Host memory DenseCrf::refine takes beside the mesh, at most: the model
// (N x C unary, 60 bytes of features and 4 of group a vertex, the
// normalised confidences while it is built), the marginals it returns
// with their packing buffer (N x C and 16 bytes a vertex), and each lattice
// build's host lists (12 bytes a lattice point, at most 6 points a vertex
// in the first table). The device buffers come on top of it (on a CPU
// device they are host memory too).
uint64_t crf_host_bytes(uint64_t vertices, uint32_t classes);

// Called with (steps done, steps in all) before the first step and after
// each lattice build and each mean-field iteration; returning false stops
// the inference there.
using CrfProgress = std::function<bool(uint32_t done, uint32_t total)>;

class DenseCrf {
 public:
  explicit DenseCrf(vk::Context& context);

  // The marginals after model.iterations iterations, N x C; none, with
  // stats->interrupted set, when the progress callback stopped it.
  std::vector<float> infer(const CrfModel& model, CrfStats* stats = nullptr);

  // The CRF on a semantic mesh: its class_confidences become the marginals
  // (the labels their argmax); an interrupted run leaves them as they were.
  // Throws std::invalid_argument for a mesh without class confidences or
  // bad parameters.
  CrfStats refine(TriangleMesh& mesh, const CrfParams& params);

  // Progress of the next runs (none by default).
  void set_progress(CrfProgress progress) { progress_ = std::move(progress); }

  // At most this many channel groups (of 4 classes) per filter pass, 1 ..
  // 6 (default 6). The CRF narrows its passes by itself for meshes whose
  // marginals are too large for one binding; tests force narrow passes with
  // this.
  void limit_pass_groups(uint32_t groups);

 private:
  vk::Context& context_;
  CrfPipelines pipelines_;
  uint32_t max_pass_groups_ = kGroupsPerPass;
  CrfProgress progress_;
};

}  // namespace semfuse::engine
