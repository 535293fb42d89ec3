#include "engine/vk/pass.h"

#include <algorithm>
#include <stdexcept>

namespace semfuse::engine::vk {

VkDescriptorType descriptor_type(BindingKind kind) {
  switch (kind) {
    case BindingKind::Uniform:
      return VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    case BindingKind::UniformTexel:
      return VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    case BindingKind::Storage:
      break;
  }
  return VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}

const char* binding_kind_name(BindingKind kind) {
  switch (kind) {
    case BindingKind::Uniform:
      return "uniform buffer";
    case BindingKind::UniformTexel:
      return "uniform texel buffer";
    case BindingKind::Storage:
      break;
  }
  return "storage buffer";
}

uint32_t PassDeclaration::descriptor_count() const {
  uint32_t n = 0;
  for (const PassBinding& b : bindings) n += b.count;
  return n;
}

PassResources& PassResources::set(std::string_view name, const BufferRange& range) {
  return set(name, std::span<const BufferRange>(&range, 1));
}

PassResources& PassResources::set(std::string_view name, std::span<const BufferRange> ranges) {
  auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.name == name; });
  if (it == entries_.end()) {
    entries_.push_back({std::string(name), {ranges.begin(), ranges.end()}});
  } else {
    it->ranges.assign(ranges.begin(), ranges.end());
  }
  return *this;
}

PassResources& PassResources::add(const PassResources& other) {
  for (const Entry& e : other.entries_) set(e.name, e.ranges);
  return *this;
}

std::span<const BufferRange> PassResources::find(std::string_view name) const {
  auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.name == name; });
  if (it == entries_.end()) return {};
  return it->ranges;
}

std::vector<BufferRange> gather_bindings(const PassDeclaration& declaration, const PassResources& resources) {
  std::vector<BufferRange> out;
  out.reserve(declaration.descriptor_count());
  for (uint32_t i = 0; i < declaration.bindings.size(); ++i) {
    const PassBinding& b = declaration.bindings[i];
    const std::span<const BufferRange> ranges = resources.find(b.name);
    if (ranges.size() != b.count) {
      throw std::logic_error("pass '" + std::string(declaration.shader) + "': binding " + std::to_string(i) + " '" +
                             std::string(b.name) + "' takes " + std::to_string(b.count) + " buffer(s), " +
                             (ranges.empty() ? std::string("none was given") : "got " + std::to_string(ranges.size())));
    }
    for (const BufferRange& r : ranges) {
      if ((b.kind == BindingKind::UniformTexel) != (r.view != VK_NULL_HANDLE)) {
        throw std::logic_error("pass '" + std::string(declaration.shader) + "': binding '" + std::string(b.name) +
                               "' is a " + binding_kind_name(b.kind) + (r.view ? ", given a texel view" :
                                                                         ", given no texel view"));
      }
    }
    out.insert(out.end(), ranges.begin(), ranges.end());
  }
  return out;
}

}  // namespace semfuse::engine::vk
