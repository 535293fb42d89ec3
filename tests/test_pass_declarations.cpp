// Every compute pass's declaration (engine/vk/pass.h) against its shader:
// spirv-cross reflects the embedded SPIR-V, and each binding's number,
// name, kind and element count, and the push-constant block's size, must be
// what the declaration says. A compute shader that no declaration covers
// fails too. No device needed.
#include <gtest/gtest.h>

#include <spirv_cross/spirv_cross.hpp>

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "engine/fusion/fusion_passes.h"
#include "engine/pass_catalog.h"
#include "engine/vk/pipeline.h"

namespace semfuse::test {
namespace {

using engine::vk::BindingKind;
using engine::vk::PassBinding;
using engine::vk::PassDeclaration;

struct ShaderBinding {
  std::string name;
  BindingKind kind = BindingKind::Storage;
  uint32_t count = 1;
};

struct ShaderInterface {
  std::map<uint32_t, ShaderBinding> bindings;  // set 0, by binding number
  std::vector<std::string> other_sets;         // resources outside set 0, or of kinds passes do not bind
  uint32_t push_constant_bytes = 0;
};

ShaderInterface reflect(std::string_view shader) {
  const std::span<const uint32_t> words = engine::vk::embedded_shader(shader);
  spirv_cross::Compiler compiler(words.data(), words.size());
  const spirv_cross::ShaderResources resources = compiler.get_shader_resources();
  ShaderInterface out;
  auto add = [&](const spirv_cross::Resource& r, BindingKind kind) {
    const uint32_t set = compiler.get_decoration(r.id, spv::DecorationDescriptorSet);
    const uint32_t binding = compiler.get_decoration(r.id, spv::DecorationBinding);
    if (set != 0) {
      out.other_sets.push_back(r.name + " in set " + std::to_string(set));
      return;
    }
    uint32_t count = 1;
    for (uint32_t n : compiler.get_type(r.type_id).array) count *= n;
    out.bindings[binding] = {r.name, kind, count};
  };
  for (const auto& r : resources.storage_buffers) add(r, BindingKind::Storage);
  for (const auto& r : resources.uniform_buffers) add(r, BindingKind::Uniform);
  for (const auto& r : resources.sampled_images) {
    if (compiler.get_type(r.type_id).image.dim == spv::DimBuffer) {
      add(r, BindingKind::UniformTexel);
    } else {
      out.other_sets.push_back(r.name + " (a sampled image)");
    }
  }
  for (const auto* kind : {&resources.storage_images, &resources.separate_images, &resources.separate_samplers}) {
    for (const auto& r : *kind) out.other_sets.push_back(r.name + " (an image or sampler)");
  }
  for (const auto& r : resources.push_constant_buffers) {
    out.push_constant_bytes =
        static_cast<uint32_t>(compiler.get_declared_struct_size(compiler.get_type(r.base_type_id)));
  }
  return out;
}

// What is wrong with `pass` against its shader, one line each; empty when
// they agree.
std::vector<std::string> mismatches(const PassDeclaration& pass) {
  std::vector<std::string> out;
  const ShaderInterface shader = reflect(pass.shader);
  for (const std::string& other : shader.other_sets) out.push_back("the shader has " + other + ", which no pass binds");
  for (uint32_t i = 0; i < pass.bindings.size(); ++i) {
    const PassBinding& declared = pass.bindings[i];
    const std::string what = "binding " + std::to_string(i) + " '" + std::string(declared.name) + "'";
    const auto it = shader.bindings.find(i);
    if (it == shader.bindings.end()) {
      out.push_back(what + " is declared, the shader has no binding " + std::to_string(i));
      continue;
    }
    const ShaderBinding& actual = it->second;
    if (actual.name != declared.name) out.push_back(what + " is '" + actual.name + "' in the shader");
    if (actual.kind != declared.kind) {
      out.push_back(what + " is declared a " + binding_kind_name(declared.kind) + ", the shader's is a " +
                    binding_kind_name(actual.kind));
    }
    if (actual.count != declared.count) {
      out.push_back(what + " is declared " + std::to_string(declared.count) + " buffer(s), the shader's array " +
                    std::to_string(actual.count));
    }
  }
  for (const auto& [binding, actual] : shader.bindings) {
    if (binding >= pass.bindings.size()) {
      out.push_back("the shader's binding " + std::to_string(binding) + " '" + actual.name + "' is not declared");
    }
  }
  if (shader.push_constant_bytes != pass.push_constant_bytes) {
    out.push_back("push constants are declared " + std::to_string(pass.push_constant_bytes) +
                  " bytes, the shader's block is " + std::to_string(shader.push_constant_bytes));
  }
  return out;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += "\n  " + l;
  return s;
}

TEST(PassDeclarations, MatchTheirShaders) {
  const auto passes = engine::all_pass_declarations();
  ASSERT_GT(passes.size(), 30u);
  for (const PassDeclaration* pass : passes) {
    const std::vector<std::string> problems = mismatches(*pass);
    EXPECT_TRUE(problems.empty()) << "pass " << pass->shader << " disagrees with its shader:" << joined(problems);
  }
}

TEST(PassDeclarations, CoverEveryComputeShaderOnce) {
  std::map<std::string, int> declared;
  for (const PassDeclaration* pass : engine::all_pass_declarations()) ++declared[std::string(pass->shader)];
  for (const auto& [shader, n] : declared) EXPECT_EQ(n, 1) << shader << " is declared " << n << " times";
  for (std::string_view name : engine::vk::embedded_shader_names()) {
    // Graphics stages keep their extension (render/label_mesh.vert); the
    // renderer's pipeline is not a compute pass.
    if (name.find('.') != std::string_view::npos) continue;
    EXPECT_EQ(declared.count(std::string(name)), 1u) << "no pass declaration for the compute shader " << name;
  }
}

// The check can fail: declarations planted wrong in each way are caught, and
// the message names the pass and the binding.
TEST(PassDeclarations, PlantedMismatchesAreReported) {
  using engine::vk::storage;
  using engine::vk::texels;
  namespace fp = engine::fusion_passes;
  const PassDeclaration& good = fp::kFindSurfaceBlocks;
  ASSERT_TRUE(mismatches(good).empty());

  const std::vector<PassBinding> bindings(good.bindings.begin(), good.bindings.end());
  auto check = [&](const std::vector<PassBinding>& planted) {
    return joined(mismatches({good.shader, planted, good.push_constant_bytes}));
  };

  std::vector<PassBinding> swapped = bindings;
  std::swap(swapped[0], swapped[1]);  // VoxelPool, MapCounters
  const std::string swapped_text = check(swapped);
  EXPECT_NE(swapped_text.find("binding 0 'MapCounters' is 'VoxelPool' in the shader"), std::string::npos)
      << swapped_text;
  EXPECT_NE(swapped_text.find("declared a storage buffer, the shader's is a uniform buffer"), std::string::npos)
      << swapped_text;

  std::vector<PassBinding> missing = bindings;
  missing.pop_back();
  EXPECT_NE(check(missing).find("binding " + std::to_string(bindings.size() - 1) + " '" +
                                std::string(bindings.back().name) + "' is not declared"),
            std::string::npos);

  std::vector<PassBinding> extra = bindings;
  extra.push_back(storage("Touched"));
  EXPECT_NE(check(extra).find("the shader has no binding " + std::to_string(bindings.size())), std::string::npos);

  std::vector<PassBinding> arrayed = bindings;
  arrayed[1].count = 2;
  EXPECT_NE(check(arrayed).find("the shader's array 1"), std::string::npos);

  std::vector<PassBinding> as_texels = bindings;
  as_texels[2] = texels(as_texels[2].name);
  EXPECT_NE(check(as_texels).find("uniform texel buffer"), std::string::npos);

  EXPECT_NE(joined(mismatches({good.shader, good.bindings, 8})).find("declared 8 bytes, the shader's block is 4"),
            std::string::npos);
}

}  // namespace
}  // namespace semfuse::test
