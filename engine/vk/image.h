#pragma once
// Device images: 2-D, one mip level, one layer, one sample, optimal tiling,
// each with its own dedicated device-local allocation (counted in the
// context's memory tally like a Buffer) and one image view over the whole
// image. The renderer's attachments are the users; layouts are the caller's
// business (render pass transitions, barriers).

#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>

namespace semfuse::engine::vk {

class Context;

struct ImageDesc {
  uint32_t width = 0, height = 0;
  VkFormat format = VK_FORMAT_UNDEFINED;
  VkImageUsageFlags usage = 0;
  VkImageAspectFlags aspect = VK_IMAGE_ASPECT_COLOR_BIT;  // of the view
};

class Image {
 public:
  Image() = default;
  Image(Context& context, const ImageDesc& desc, std::string name);
  ~Image();
  Image(Image&& other) noexcept;
  Image& operator=(Image&& other) noexcept;
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;

  bool valid() const { return image_ != VK_NULL_HANDLE; }
  VkImage handle() const { return image_; }
  VkImageView view() const { return view_; }
  VkFormat format() const { return desc_.format; }
  uint32_t width() const { return desc_.width; }
  uint32_t height() const { return desc_.height; }
  const std::string& name() const { return name_; }

 private:
  void release();

  Context* context_ = nullptr;
  VkImage image_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize allocation_size_ = 0;
  ImageDesc desc_;
  std::string name_;
};

}  // namespace semfuse::engine::vk
