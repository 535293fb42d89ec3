#include "engine/vk/image.h"

#include <stdexcept>
#include <utility>

#include "engine/vk/context.h"
#include "engine/vk/error.h"

namespace semfuse::engine::vk {

Image::Image(Context& context, const ImageDesc& desc, std::string name)
    : context_(&context), desc_(desc), name_(std::move(name)) {
  if (desc.width == 0 || desc.height == 0) {
    throw std::invalid_argument("image '" + name_ + "' has size " + std::to_string(desc.width) + "x" +
                                std::to_string(desc.height));
  }
  VkDevice device = context.device();
  VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ici.imageType = VK_IMAGE_TYPE_2D;
  ici.format = desc.format;
  ici.extent = {desc.width, desc.height, 1};
  ici.mipLevels = 1;
  ici.arrayLayers = 1;
  ici.samples = VK_SAMPLE_COUNT_1_BIT;
  ici.tiling = VK_IMAGE_TILING_OPTIMAL;
  ici.usage = desc.usage;
  ici.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  SEMFUSE_VK_CHECK(vkCreateImage(device, &ici, nullptr, &image_));

  try {
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(device, image_, &req);
    context.check_allocation(req.size, "image '" + name_ + "'");
    const uint32_t type = context.memory_type(req.memoryTypeBits, 0, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    VkMemoryDedicatedAllocateInfo dai{VK_STRUCTURE_TYPE_MEMORY_DEDICATED_ALLOCATE_INFO};
    dai.image = image_;
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.pNext = &dai;
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = type;
    const VkResult r = vkAllocateMemory(device, &mai, nullptr, &memory_);
    if (r != VK_SUCCESS) {
      throw VulkanError("could not allocate " + std::to_string(req.size) + " bytes of device memory for image '" +
                            name_ + "' (" + result_name(r) + ")",
                        r);
    }
    allocation_size_ = req.size;
    context.note_allocation(allocation_size_);
    SEMFUSE_VK_CHECK(vkBindImageMemory(device, image_, memory_, 0));

    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = image_;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = desc.format;
    vci.subresourceRange = {desc.aspect, 0, 1, 0, 1};
    SEMFUSE_VK_CHECK(vkCreateImageView(device, &vci, nullptr, &view_));
  } catch (...) {
    release();
    throw;
  }
}

Image::~Image() { release(); }

Image::Image(Image&& other) noexcept { *this = std::move(other); }

Image& Image::operator=(Image&& other) noexcept {
  if (this != &other) {
    release();
    context_ = std::exchange(other.context_, nullptr);
    image_ = std::exchange(other.image_, VK_NULL_HANDLE);
    view_ = std::exchange(other.view_, VK_NULL_HANDLE);
    memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
    allocation_size_ = std::exchange(other.allocation_size_, 0);
    desc_ = other.desc_;
    name_ = std::move(other.name_);
  }
  return *this;
}

void Image::release() {
  if (!context_) return;
  VkDevice device = context_->device();
  if (view_ != VK_NULL_HANDLE) vkDestroyImageView(device, view_, nullptr);
  if (image_ != VK_NULL_HANDLE) vkDestroyImage(device, image_, nullptr);
  if (memory_ != VK_NULL_HANDLE) {
    vkFreeMemory(device, memory_, nullptr);
    context_->note_free(allocation_size_);
  }
  view_ = VK_NULL_HANDLE;
  image_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  context_ = nullptr;
}

}  // namespace semfuse::engine::vk
