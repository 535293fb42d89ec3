#pragma once
// engine/render: a headless rasterizer for labelled meshes. A RenderMesh is a
// mesh uploaded once into device-local vertex and index buffers; a
// MeshRenderer, built once per image size, draws one from a pinhole camera
// into offscreen attachments and reads them back as a RenderedView (depth,
// colour, label, instance; conventions in render_types.h). No window,
// swapchain or surface: a graphics pipeline and a render pass on the
// context's queue, which must do graphics as well as compute.
//
// What each pixel holds (the CPU twin, tests/reference/ray_caster.h, follows
// the same rules):
// - the nearest surface with camera z in [near, far] whose triangle covers
//   the pixel centre under Vulkan's rasterization rules (top-left fill rule,
//   so a pixel on an edge two triangles share belongs to exactly one);
// - depth: camera z interpolated perspective-correctly into an R32_SFLOAT
//   attachment (not the depth buffer's value); the depth test runs on a
//   separate D32 buffer with reversed z; between triangles at exactly equal
//   depth the one drawn first (lower in the index list) wins;
// - colour: the vertex colours interpolated perspective-correctly, RGBA8;
// - label and instance (R16_UINT): flat, from the provoking vertex, which
//   is Vulkan's default, the first index of each triangle: a triangle's
//   values are its first vertex's;
// - triangle (R32_UINT, only when the renderer is built with triangle ids):
//   the triangle's index in the index list / 3, plus 1, from gl_PrimitiveID;
//   what a caller needs to tell which triangles a camera saw;
// - back faces are drawn like front faces: scans see both sides of thin
//   things and reconstructed meshes can be open, so culling would punch
//   holes where a camera looks at a surface from behind.
//
// A renderer submits to the context's one queue and waits; like the compute
// stages it is used from one thread at a time.

#include <vulkan/vulkan.h>

#include <cstdint>
#include <vector>

#include "engine/render/render_types.h"
#include "engine/vk/buffer.h"
#include "engine/vk/commands.h"
#include "engine/vk/image.h"

namespace semfuse::engine {

namespace vk {
class Context;
}

// The device limits a RenderMesh must fit. of() reads them from the device;
// tests pass smaller ones to see the errors.
struct RenderMeshLimits {
  VkDeviceSize max_buffer_bytes = 0;  // one vertex or index buffer: maxMemoryAllocationSize
  uint32_t max_index_value = 0;       // the largest vertex index a draw may use
  static RenderMeshLimits of(const vk::Context& context);
};

class RenderMesh {
 public:
  // Validates the mesh (LabelledMeshView::validate), checks it against the
  // limits (std::runtime_error naming the array, its size and the limit) and
  // uploads it: positions as float xyz, colours packed to RGBA8, label and
  // instance interleaved as 16-bit pairs, indices as uint32; device-local,
  // through a staging buffer where that memory is not host-visible.
  RenderMesh(vk::Context& context, const LabelledMeshView& mesh);
  RenderMesh(vk::Context& context, const LabelledMeshView& mesh, const RenderMeshLimits& limits);

  uint32_t vertex_count() const { return vertex_count_; }
  uint32_t index_count() const { return index_count_; }

 private:
  friend class MeshRenderer;
  uint32_t vertex_count_ = 0;
  uint32_t index_count_ = 0;
  vk::Buffer positions_;  // empty (invalid) buffers when the mesh has no triangles
  vk::Buffer colors_;
  vk::Buffer ids_;
  vk::Buffer indices_;
};

class MeshRenderer {
 public:
  // Builds the render pass, pipeline, attachments and readback buffer for
  // width x height images; with `triangle_ids` a fifth attachment holds
  // each pixel's triangle (RenderedView::triangle). Throws
  // std::runtime_error when the queue cannot do graphics, an attachment
  // format is unsupported, the size exceeds the device's framebuffer limits,
  // or triangle ids are asked of a device without
  // DeviceLimits::fragment_primitive_id.
  MeshRenderer(vk::Context& context, uint32_t width, uint32_t height, bool triangle_ids = false);
  ~MeshRenderer();
  MeshRenderer(const MeshRenderer&) = delete;
  MeshRenderer& operator=(const MeshRenderer&) = delete;

  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }
  bool triangle_ids() const { return triangle_ids_; }

  // Records the draw, submits, waits and reads back. The camera must be
  // valid (RenderCamera::validate) and of this renderer's size
  // (std::invalid_argument otherwise). The second form reuses `out`'s storage.
  RenderedView render(const RenderMesh& mesh, const RenderCamera& camera);
  void render(const RenderMesh& mesh, const RenderCamera& camera, RenderedView& out);

  // Device time of the last render: "render" and "readback".
  const std::vector<vk::StageTime>& stage_times() const { return recorder_.stage_times(); }

 private:
  void create_render_pass();
  void create_framebuffer();
  void create_pipeline();
  void release();

  vk::Context& context_;
  uint32_t width_ = 0, height_ = 0;
  bool triangle_ids_ = false;
  uint32_t color_attachments_ = 4;  // 5 with triangle ids
  vk::Image depth_image_;     // camera z, R32_SFLOAT
  vk::Image color_image_;     // R8G8B8A8_UNORM
  vk::Image label_image_;     // R16_UINT
  vk::Image instance_image_;  // R16_UINT
  vk::Image triangle_image_;  // R32_UINT, with triangle ids only
  vk::Image depth_buffer_;    // D32_SFLOAT, reversed z
  vk::Buffer readback_;       // the colour attachments, one after another
  VkDeviceSize readback_offsets_[5] = {0, 0, 0, 0, 0};
  VkRenderPass render_pass_ = VK_NULL_HANDLE;
  VkFramebuffer framebuffer_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  vk::CommandRecorder recorder_;
};

}  // namespace semfuse::engine
