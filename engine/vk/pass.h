#pragma once
// Compute passes, each declared once. A PassDeclaration names the pass's
// shader, each of its bindings (binding i is bindings[i]: the name the
// shader gives the buffer block or texel buffer, its kind and its element
// count) and the bytes of its push constants. The declaration builds the
// pipeline layout (ComputePipeline), and at dispatch the pass takes each
// binding's buffers, by that name, from a PassResources that the modules
// owning the buffers fill: a buffer is named where it lives, not counted
// into place at every dispatch, and a shader block name shared by several
// passes (common/block_hash.glsl's BlockHashTable, say) is one resource.
//
// Declarations are constexpr tables in each module's *_passes.h, listed by
// engine/pass_catalog.h. tests/test_pass_declarations.cpp reflects every
// embedded shader's SPIR-V (spirv-cross) and fails, naming the pass, where
// a declaration disagrees with its shader's bindings or push-constant size,
// and for a compute shader that no declaration covers.

#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/vk/buffer.h"

namespace semfuse::engine::vk {

enum class BindingKind { Storage, Uniform, UniformTexel };

VkDescriptorType descriptor_type(BindingKind kind);
const char* binding_kind_name(BindingKind kind);

struct PassBinding {
  std::string_view name;  // the shader's block name (buffers) or variable name (texel buffers)
  BindingKind kind = BindingKind::Storage;
  uint32_t count = 1;  // > 1: an array of buffers at this binding
};

constexpr PassBinding storage(std::string_view name, uint32_t count = 1) {
  return {name, BindingKind::Storage, count};
}
constexpr PassBinding uniform(std::string_view name) { return {name, BindingKind::Uniform, 1}; }
constexpr PassBinding texels(std::string_view name, uint32_t count = 1) {
  return {name, BindingKind::UniformTexel, count};
}

struct PassDeclaration {
  std::string_view shader;               // "fusion/allocate_blocks" for shaders/fusion/allocate_blocks.comp
  std::span<const PassBinding> bindings;  // binding i = bindings[i]
  uint32_t push_constant_bytes = 0;
  // Buffer ranges one dispatch passes: the sum of the bindings' counts.
  uint32_t descriptor_count() const;
};

// The buffers passes bind, by binding name. Modules fill one with what
// they own (SparseVolume::resources(), say); a caller adds or replaces the
// per-dispatch ones with set().
class PassResources {
 public:
  // Binds `name` to `range` (an array binding: to `ranges`), replacing
  // what it was bound to.
  PassResources& set(std::string_view name, const BufferRange& range);
  PassResources& set(std::string_view name, std::span<const BufferRange> ranges);
  // Every entry of `other`, replacing those of the same names.
  PassResources& add(const PassResources& other);
  // The ranges bound to `name`; empty when none are.
  std::span<const BufferRange> find(std::string_view name) const;

 private:
  struct Entry {
    std::string name;
    std::vector<BufferRange> ranges;
  };
  std::vector<Entry> entries_;
};

// `declaration`'s buffers from `resources`, one range per descriptor in
// binding order. Throws std::logic_error naming the pass and the binding
// when a binding has no buffers or the wrong number of them.
std::vector<BufferRange> gather_bindings(const PassDeclaration& declaration, const PassResources& resources);

}  // namespace semfuse::engine::vk
