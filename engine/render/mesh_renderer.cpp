#include "engine/render/mesh_renderer.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "engine/vk/error.h"
#include "engine/vk/pipeline.h"

namespace semfuse::engine {
namespace {

// Host mirror of the push-constant block in shaders/render/label_mesh.vert.
struct CameraPush {
  float world_to_camera[12];  // rows of [R | t]
  float projection[4];
  float depth_map[4];
};
static_assert(sizeof(CameraPush) == 80);

constexpr VkFormat kDepthFormat = VK_FORMAT_R32_SFLOAT;
constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;
constexpr VkFormat kIdFormat = VK_FORMAT_R16_UINT;
constexpr VkFormat kTriangleFormat = VK_FORMAT_R32_UINT;
constexpr VkFormat kDepthBufferFormat = VK_FORMAT_D32_SFLOAT;
// Depth, colour, label, instance and, with triangle ids, triangle.
constexpr uint32_t kMaxColorAttachments = 5;

const char* format_name(VkFormat format) {
  switch (format) {
    case VK_FORMAT_R32_SFLOAT: return "R32_SFLOAT";
    case VK_FORMAT_R8G8B8A8_UNORM: return "R8G8B8A8_UNORM";
    case VK_FORMAT_R16_UINT: return "R16_UINT";
    case VK_FORMAT_R32_UINT: return "R32_UINT";
    case VK_FORMAT_D32_SFLOAT: return "D32_SFLOAT";
    case VK_FORMAT_R32G32B32_SFLOAT: return "R32G32B32_SFLOAT";
    case VK_FORMAT_R16G16_UINT: return "R16G16_UINT";
    default: return "(format)";
  }
}

void require_format(const vk::Context& context, VkFormat format, VkFormatFeatureFlags features, bool buffer,
                    const char* use) {
  VkFormatProperties props{};
  vkGetPhysicalDeviceFormatProperties(context.physical_device(), format, &props);
  const VkFormatFeatureFlags have = buffer ? props.bufferFeatures : props.optimalTilingFeatures;
  if ((have & features) != features) {
    throw std::runtime_error("Vulkan device '" + context.device_name() + "' does not support " +
                             format_name(format) + " as " + use + ", which the renderer needs");
  }
}

VkDeviceSize align_up(VkDeviceSize n, VkDeviceSize a) { return (n + a - 1) / a * a; }

// Builds a device-local buffer whose contents `write` produces: in place
// where the memory is host-visible, else in a staging buffer and a copy
// that is made visible to vertex input before any later draw.
template <typename Write>
vk::Buffer make_mesh_buffer(vk::Context& context, VkDeviceSize bytes, const std::string& name, Write&& write) {
  vk::Buffer buffer(context, bytes, vk::MemoryUse::Device, name);
  if (buffer.mapped()) {
    write(buffer.mapped());
    buffer.flush();  // host writes before the submission are visible to it
    return buffer;
  }
  vk::Buffer staging(context, bytes, vk::MemoryUse::Upload, name + " staging");
  write(staging.mapped());
  staging.flush();
  vk::CommandRecorder rec(context, 0);
  rec.begin();
  rec.copy(staging, 0, buffer, 0, bytes);
  rec.memory_barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_VERTEX_INPUT_BIT,
                     VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_INDEX_READ_BIT);
  rec.submit_and_wait();
  return buffer;
}

void check_buffer_fits(const char* what, size_t count, const char* unit, VkDeviceSize bytes,
                       const RenderMeshLimits& limits) {
  if (bytes > limits.max_buffer_bytes) {
    throw std::runtime_error("render mesh: the " + std::string(what) + " of " + std::to_string(count) + " " + unit +
                             " need " + std::to_string(bytes) + " bytes, over the " +
                             std::to_string(limits.max_buffer_bytes) +
                             " bytes one buffer may hold on this device (maxMemoryAllocationSize)");
  }
}

CameraPush make_push(const RenderCamera& camera) {
  CameraPush p{};
  const Eigen::Matrix4d w2c = camera.world_to_camera();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) p.world_to_camera[r * 4 + c] = static_cast<float>(w2c(r, c));
  }
  // Framebuffer x = u + 0.5 with u = fx x / z + cx: ndc x = (2u + 1) / W - 1,
  // times clip w = z. Likewise for y; Vulkan's framebuffer y grows down, as v does.
  const double w = camera.width, h = camera.height;
  const PinholeIntrinsics& k = camera.intrinsics;
  p.projection[0] = static_cast<float>(2.0 * k.fx / w);
  p.projection[1] = static_cast<float>((2.0 * k.cx + 1.0) / w - 1.0);
  p.projection[2] = static_cast<float>(2.0 * k.fy / h);
  p.projection[3] = static_cast<float>((2.0 * k.cy + 1.0) / h - 1.0);
  // Reversed z: depth = n (f - z) / ((f - n) z), 1 at the near plane and 0 at
  // the far one, so Vulkan's clipping to 0 <= depth <= 1 keeps near <= z <= far.
  const double n = camera.near_m, f = camera.far_m;
  p.depth_map[0] = static_cast<float>(n * f / (f - n));
  p.depth_map[1] = static_cast<float>(n / (f - n));
  return p;
}

}  // namespace

RenderMeshLimits RenderMeshLimits::of(const vk::Context& context) {
  return {context.limits().max_buffer_size, context.limits().max_draw_indexed_index_value};
}

RenderMesh::RenderMesh(vk::Context& context, const LabelledMeshView& mesh)
    : RenderMesh(context, mesh, RenderMeshLimits::of(context)) {}

RenderMesh::RenderMesh(vk::Context& context, const LabelledMeshView& mesh, const RenderMeshLimits& limits) {
  mesh.validate();
  const size_t n = mesh.vertex_count();
  const size_t indices = mesh.indices.size();
  if (n > 0 && n - 1 > limits.max_index_value) {
    throw std::runtime_error("render mesh: " + std::to_string(n) + " vertices, but indexed draws on this device reach " +
                             std::to_string(static_cast<uint64_t>(limits.max_index_value) + 1) +
                             " at most (maxDrawIndexedIndexValue)");
  }
  if (indices > UINT32_MAX) {
    throw std::runtime_error("render mesh: " + std::to_string(indices) + " indices, over the 2^32 - 1 one draw takes");
  }
  check_buffer_fits("positions", n, "vertices", VkDeviceSize(n) * 12, limits);
  check_buffer_fits("colours", n, "vertices", VkDeviceSize(n) * 4, limits);
  check_buffer_fits("labels and instances", n, "vertices", VkDeviceSize(n) * 4, limits);
  check_buffer_fits("indices", indices / 3, "triangles", VkDeviceSize(indices) * 4, limits);
  vertex_count_ = static_cast<uint32_t>(n);
  index_count_ = static_cast<uint32_t>(indices);
  if (indices == 0) return;  // nothing to draw; Vulkan buffers cannot be empty

  positions_ = make_mesh_buffer(context, VkDeviceSize(n) * 12, "render mesh positions",
                                [&](void* dst) { std::memcpy(dst, mesh.positions.data(), n * 12); });
  // Three-byte vertex formats are optional in Vulkan; RGBA8 is not.
  colors_ = make_mesh_buffer(context, VkDeviceSize(n) * 4, "render mesh colours", [&](void* dst) {
    auto* out = static_cast<uint8_t*>(dst);
    for (size_t i = 0; i < n; ++i) {
      out[4 * i + 0] = mesh.colors[3 * i + 0];
      out[4 * i + 1] = mesh.colors[3 * i + 1];
      out[4 * i + 2] = mesh.colors[3 * i + 2];
      out[4 * i + 3] = 255;
    }
  });
  ids_ = make_mesh_buffer(context, VkDeviceSize(n) * 4, "render mesh labels", [&](void* dst) {
    auto* out = static_cast<uint16_t*>(dst);
    for (size_t i = 0; i < n; ++i) {
      out[2 * i + 0] = mesh.labels[i];
      out[2 * i + 1] = mesh.instances[i];
    }
  });
  indices_ = make_mesh_buffer(context, VkDeviceSize(indices) * 4, "render mesh indices",
                              [&](void* dst) { std::memcpy(dst, mesh.indices.data(), indices * 4); });
}

MeshRenderer::MeshRenderer(vk::Context& context, uint32_t width, uint32_t height, bool triangle_ids)
    : context_(context),
      width_(width),
      height_(height),
      triangle_ids_(triangle_ids),
      color_attachments_(triangle_ids ? 5 : 4),
      recorder_(context, 4) {
  if (!(context.queue_flags() & VK_QUEUE_GRAPHICS_BIT)) {
    throw std::runtime_error("Vulkan device '" + context.device_name() +
                             "': the queue semfuse uses cannot do graphics, and the renderer needs a queue that "
                             "does both compute and graphics");
  }
  VkPhysicalDeviceProperties props{};
  vkGetPhysicalDeviceProperties(context.physical_device(), &props);
  const VkPhysicalDeviceLimits& l = props.limits;
  const uint32_t max_w = std::min({l.maxFramebufferWidth, l.maxImageDimension2D, l.maxViewportDimensions[0]});
  const uint32_t max_h = std::min({l.maxFramebufferHeight, l.maxImageDimension2D, l.maxViewportDimensions[1]});
  if (width == 0 || height == 0 || width > max_w || height > max_h) {
    throw std::runtime_error("renderer: image size " + std::to_string(width) + "x" + std::to_string(height) +
                             " is outside 1x1 .. " + std::to_string(max_w) + "x" + std::to_string(max_h) +
                             " on this device");
  }
  if (l.maxColorAttachments < color_attachments_ || l.maxFragmentOutputAttachments < color_attachments_) {
    throw std::runtime_error("Vulkan device '" + context.device_name() + "' has fewer than " +
                             std::to_string(color_attachments_) + " colour attachments");
  }
  if (triangle_ids && !context.limits().fragment_primitive_id) {
    throw std::runtime_error("Vulkan device '" + context.device_name() +
                             "' has no geometryShader feature, which the renderer's triangle ids need "
                             "(gl_PrimitiveID in a fragment shader)");
  }
  const VkFormatFeatureFlags attachment = VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT | VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
  require_format(context, kDepthFormat, attachment, false, "a colour attachment");
  require_format(context, kColorFormat, attachment, false, "a colour attachment");
  require_format(context, kIdFormat, attachment, false, "a colour attachment");
  if (triangle_ids) require_format(context, kTriangleFormat, attachment, false, "a colour attachment");
  require_format(context, kDepthBufferFormat, VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT, false,
                 "a depth attachment");
  require_format(context, VK_FORMAT_R32G32B32_SFLOAT, VK_FORMAT_FEATURE_VERTEX_BUFFER_BIT, true, "a vertex attribute");
  require_format(context, kColorFormat, VK_FORMAT_FEATURE_VERTEX_BUFFER_BIT, true, "a vertex attribute");
  require_format(context, VK_FORMAT_R16G16_UINT, VK_FORMAT_FEATURE_VERTEX_BUFFER_BIT, true, "a vertex attribute");

  const VkImageUsageFlags color_usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  depth_image_ = vk::Image(context, {width, height, kDepthFormat, color_usage}, "render depth");
  color_image_ = vk::Image(context, {width, height, kColorFormat, color_usage}, "render colour");
  label_image_ = vk::Image(context, {width, height, kIdFormat, color_usage}, "render label");
  instance_image_ = vk::Image(context, {width, height, kIdFormat, color_usage}, "render instance");
  if (triangle_ids) triangle_image_ = vk::Image(context, {width, height, kTriangleFormat, color_usage}, "render triangle");
  depth_buffer_ = vk::Image(context,
                            {width, height, kDepthBufferFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                             VK_IMAGE_ASPECT_DEPTH_BIT},
                            "render depth buffer");

  const VkDeviceSize pixels = VkDeviceSize(width) * height;
  const VkDeviceSize texel_bytes[kMaxColorAttachments] = {4, 4, 2, 2, 4};
  VkDeviceSize offset = 0;
  for (uint32_t i = 0; i < color_attachments_; ++i) {
    readback_offsets_[i] = offset;
    offset = align_up(offset + pixels * texel_bytes[i], 16);  // copy offsets must be multiples of 4
  }
  readback_ = vk::Buffer(context, offset, vk::MemoryUse::Readback, "render readback");

  try {
    create_render_pass();
    create_framebuffer();
    create_pipeline();
  } catch (...) {
    release();
    throw;
  }
}

MeshRenderer::~MeshRenderer() { release(); }

void MeshRenderer::release() {
  VkDevice device = context_.device();
  if (pipeline_) vkDestroyPipeline(device, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(device, layout_, nullptr);
  if (framebuffer_) vkDestroyFramebuffer(device, framebuffer_, nullptr);
  if (render_pass_) vkDestroyRenderPass(device, render_pass_, nullptr);
  pipeline_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  framebuffer_ = VK_NULL_HANDLE;
  render_pass_ = VK_NULL_HANDLE;
}

void MeshRenderer::create_render_pass() {
  const uint32_t n = color_attachments_;
  VkAttachmentDescription attachments[kMaxColorAttachments + 1]{};
  const VkFormat formats[kMaxColorAttachments] = {kDepthFormat, kColorFormat, kIdFormat, kIdFormat, kTriangleFormat};
  for (uint32_t i = 0; i < n; ++i) {
    attachments[i].format = formats[i];
    attachments[i].samples = VK_SAMPLE_COUNT_1_BIT;
    attachments[i].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    attachments[i].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    attachments[i].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    attachments[i].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    attachments[i].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;  // every render clears everything
    attachments[i].finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  }
  VkAttachmentDescription& depth = attachments[n];
  depth.format = kDepthBufferFormat;
  depth.samples = VK_SAMPLE_COUNT_1_BIT;
  depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  depth.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  depth.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  depth.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  depth.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  depth.finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;

  VkAttachmentReference color_refs[kMaxColorAttachments];
  for (uint32_t i = 0; i < n; ++i) color_refs[i] = {i, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkAttachmentReference depth_ref{n, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
  VkSubpassDescription subpass{};
  subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  subpass.colorAttachmentCount = n;
  subpass.pColorAttachments = color_refs;
  subpass.pDepthStencilAttachment = &depth_ref;

  VkSubpassDependency deps[2]{};
  // Before: the previous render's readback copies read the colour images and
  // its depth test wrote the depth buffer; this render's clears overwrite both.
  deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
  deps[0].dstSubpass = 0;
  deps[0].srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
  deps[0].srcAccessMask = VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
  deps[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT |
                         VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
  deps[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                          VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
  // After: the readback copies read what the subpass wrote.
  deps[1].srcSubpass = 0;
  deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
  deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
  deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;

  VkRenderPassCreateInfo rpci{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
  rpci.attachmentCount = n + 1;
  rpci.pAttachments = attachments;
  rpci.subpassCount = 1;
  rpci.pSubpasses = &subpass;
  rpci.dependencyCount = 2;
  rpci.pDependencies = deps;
  SEMFUSE_VK_CHECK(vkCreateRenderPass(context_.device(), &rpci, nullptr, &render_pass_));
}

void MeshRenderer::create_framebuffer() {
  VkImageView views[kMaxColorAttachments + 1] = {depth_image_.view(), color_image_.view(), label_image_.view(),
                                                 instance_image_.view()};
  if (triangle_ids_) views[4] = triangle_image_.view();
  views[color_attachments_] = depth_buffer_.view();
  VkFramebufferCreateInfo fci{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
  fci.renderPass = render_pass_;
  fci.attachmentCount = color_attachments_ + 1;
  fci.pAttachments = views;
  fci.width = width_;
  fci.height = height_;
  fci.layers = 1;
  SEMFUSE_VK_CHECK(vkCreateFramebuffer(context_.device(), &fci, nullptr, &framebuffer_));
}

void MeshRenderer::create_pipeline() {
  VkDevice device = context_.device();
  VkPushConstantRange pcr{VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(CameraPush)};
  VkPipelineLayoutCreateInfo plci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  plci.pushConstantRangeCount = 1;
  plci.pPushConstantRanges = &pcr;
  SEMFUSE_VK_CHECK(vkCreatePipelineLayout(device, &plci, nullptr, &layout_));

  const char* names[2] = {"render/label_mesh.vert",
                          triangle_ids_ ? "render/label_mesh_triangles.frag" : "render/label_mesh.frag"};
  const VkShaderStageFlagBits stage_bits[2] = {VK_SHADER_STAGE_VERTEX_BIT, VK_SHADER_STAGE_FRAGMENT_BIT};
  VkShaderModule modules[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};
  VkPipelineShaderStageCreateInfo stages[2]{};
  auto destroy_modules = [&] {
    for (VkShaderModule m : modules) {
      if (m) vkDestroyShaderModule(device, m, nullptr);
    }
  };
  try {
    for (int i = 0; i < 2; ++i) {
      const std::span<const uint32_t> code = vk::embedded_shader(names[i]);
      VkShaderModuleCreateInfo smci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
      smci.codeSize = code.size() * sizeof(uint32_t);
      smci.pCode = code.data();
      SEMFUSE_VK_CHECK(vkCreateShaderModule(device, &smci, nullptr, &modules[i]));
      stages[i].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
      stages[i].stage = stage_bits[i];
      stages[i].module = modules[i];
      stages[i].pName = "main";
    }
  } catch (...) {
    destroy_modules();
    throw;
  }

  const VkVertexInputBindingDescription bindings[3] = {
      {0, 12, VK_VERTEX_INPUT_RATE_VERTEX}, {1, 4, VK_VERTEX_INPUT_RATE_VERTEX}, {2, 4, VK_VERTEX_INPUT_RATE_VERTEX}};
  const VkVertexInputAttributeDescription attributes[3] = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                           {1, 1, kColorFormat, 0},
                                                           {2, 2, VK_FORMAT_R16G16_UINT, 0}};
  VkPipelineVertexInputStateCreateInfo vertex_input{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  vertex_input.vertexBindingDescriptionCount = 3;
  vertex_input.pVertexBindingDescriptions = bindings;
  vertex_input.vertexAttributeDescriptionCount = 3;
  vertex_input.pVertexAttributeDescriptions = attributes;

  VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;

  const VkViewport viewport{0.0f, 0.0f, static_cast<float>(width_), static_cast<float>(height_), 0.0f, 1.0f};
  const VkRect2D scissor{{0, 0}, {width_, height_}};
  VkPipelineViewportStateCreateInfo viewport_state{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  viewport_state.viewportCount = 1;
  viewport_state.pViewports = &viewport;
  viewport_state.scissorCount = 1;
  viewport_state.pScissors = &scissor;

  VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  raster.polygonMode = VK_POLYGON_MODE_FILL;
  raster.cullMode = VK_CULL_MODE_NONE;  // both sides render, see the header
  raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  raster.lineWidth = 1.0f;

  VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;

  VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  depth.depthTestEnable = VK_TRUE;
  depth.depthWriteEnable = VK_TRUE;
  depth.depthCompareOp = VK_COMPARE_OP_GREATER;  // reversed z; a tie keeps the triangle drawn first

  VkPipelineColorBlendAttachmentState blend[kMaxColorAttachments]{};
  for (auto& b : blend) {
    b.blendEnable = VK_FALSE;
    b.colorWriteMask =
        VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
  }
  VkPipelineColorBlendStateCreateInfo blend_state{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  blend_state.attachmentCount = color_attachments_;
  blend_state.pAttachments = blend;

  VkGraphicsPipelineCreateInfo gpci{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
  gpci.stageCount = 2;
  gpci.pStages = stages;
  gpci.pVertexInputState = &vertex_input;
  gpci.pInputAssemblyState = &assembly;
  gpci.pViewportState = &viewport_state;
  gpci.pRasterizationState = &raster;
  gpci.pMultisampleState = &multisample;
  gpci.pDepthStencilState = &depth;
  gpci.pColorBlendState = &blend_state;
  gpci.layout = layout_;
  gpci.renderPass = render_pass_;
  gpci.subpass = 0;
  const Stopwatch clock;
  const VkResult r = vkCreateGraphicsPipelines(device, VK_NULL_HANDLE, 1, &gpci, nullptr, &pipeline_);
  if (const char* log = std::getenv("SEMFUSE_LOG_PIPELINES"); log && *log && *log != '0') {
    std::fprintf(stderr, "semfuse: pipeline render/label_mesh (%ux%u) built in %.1f ms\n", width_, height_,
                 clock.elapsed_ms());
  }
  destroy_modules();
  vk::check(r, "vkCreateGraphicsPipelines(render/label_mesh)");
}

RenderedView MeshRenderer::render(const RenderMesh& mesh, const RenderCamera& camera) {
  RenderedView view;
  render(mesh, camera, view);
  return view;
}

void MeshRenderer::render(const RenderMesh& mesh, const RenderCamera& camera, RenderedView& out) {
  camera.validate();
  if (camera.width != width_ || camera.height != height_) {
    throw std::invalid_argument("render camera is " + std::to_string(camera.width) + "x" +
                                std::to_string(camera.height) + " but the renderer was built for " +
                                std::to_string(width_) + "x" + std::to_string(height_));
  }
  const CameraPush push = make_push(camera);

  recorder_.begin();
  VkCommandBuffer cmd = recorder_.handle();
  recorder_.mark("render");
  // All zero: no surface is depth 0, colour (0, 0, 0, 0), label, instance
  // and triangle 0; the depth buffer's 0 is the far plane (reversed z).
  VkClearValue clears[kMaxColorAttachments + 1]{};
  clears[color_attachments_].depthStencil = {0.0f, 0};
  VkRenderPassBeginInfo rpbi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rpbi.renderPass = render_pass_;
  rpbi.framebuffer = framebuffer_;
  rpbi.renderArea = {{0, 0}, {width_, height_}};
  rpbi.clearValueCount = color_attachments_ + 1;
  rpbi.pClearValues = clears;
  vkCmdBeginRenderPass(cmd, &rpbi, VK_SUBPASS_CONTENTS_INLINE);
  if (mesh.index_count_ > 0) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_);
    vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(CameraPush), &push);
    const VkBuffer buffers[3] = {mesh.positions_.handle(), mesh.colors_.handle(), mesh.ids_.handle()};
    const VkDeviceSize offsets[3] = {0, 0, 0};
    vkCmdBindVertexBuffers(cmd, 0, 3, buffers, offsets);
    vkCmdBindIndexBuffer(cmd, mesh.indices_.handle(), 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, mesh.index_count_, 1, 0, 0, 0);
  }
  vkCmdEndRenderPass(cmd);

  recorder_.mark("readback");
  const vk::Image* images[kMaxColorAttachments] = {&depth_image_, &color_image_, &label_image_, &instance_image_,
                                                  &triangle_image_};
  for (uint32_t i = 0; i < color_attachments_; ++i) {
    VkBufferImageCopy region{};
    region.bufferOffset = readback_offsets_[i];
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {width_, height_, 1};
    vkCmdCopyImageToBuffer(cmd, images[i]->handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback_.handle(), 1,
                           &region);
  }
  recorder_.host_barrier();
  recorder_.submit_and_wait();

  readback_.invalidate();
  out.reset(width_, height_, triangle_ids_);
  const size_t pixels = out.pixel_count();
  const auto* base = static_cast<const uint8_t*>(readback_.mapped());
  std::memcpy(out.depth.data(), base + readback_offsets_[0], pixels * sizeof(float));
  std::memcpy(out.rgba.data(), base + readback_offsets_[1], pixels * 4);
  std::memcpy(out.label.data(), base + readback_offsets_[2], pixels * sizeof(uint16_t));
  std::memcpy(out.instance.data(), base + readback_offsets_[3], pixels * sizeof(uint16_t));
  if (triangle_ids_) std::memcpy(out.triangle.data(), base + readback_offsets_[4], pixels * sizeof(uint32_t));
}

}  // namespace semfuse::engine
