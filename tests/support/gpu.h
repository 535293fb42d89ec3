#pragma once
// Shared fixtures for the test suite: one Vulkan context per test binary
// (creating one costs far more than most tests), a fixture that fails a test
// on any validation-layer message, and the optional ../shared data folder.

#include <gtest/gtest.h>

#include <filesystem>
#include <optional>

#include "engine/vk/context.h"

namespace semfuse::test {

// The test binary's Vulkan context, created on first use.
engine::vk::Context& gpu();

// Base for every test that touches the GPU: each validation warning or error
// raised while the test ran becomes a failure of that test.
class GpuTest : public testing::Test {
 protected:
  void SetUp() override { gpu().clear_validation_messages(); }
  void TearDown() override {
    for (const auto& m : gpu().validation_messages()) ADD_FAILURE() << "Vulkan validation: " << m;
    gpu().clear_validation_messages();
  }
  engine::vk::Context& ctx() { return gpu(); }
};

// ../shared/data when present (SEMFUSE_SHARED_DIR points at ../shared);
// tests that need it GTEST_SKIP() when this is empty.
std::optional<std::filesystem::path> shared_data_dir();

}  // namespace semfuse::test
