#include "tests/support/gpu.h"

#include <cstdlib>
#include <memory>

namespace semfuse::test {

engine::vk::Context& gpu() {
  static std::unique_ptr<engine::vk::Context> context = [] {
    engine::vk::ContextOptions options;
    return std::make_unique<engine::vk::Context>(options);
  }();
  return *context;
}

std::optional<std::filesystem::path> shared_data_dir() {
  const char* env = std::getenv("SEMFUSE_SHARED_DIR");
  std::filesystem::path root = env ? std::filesystem::path(env) : std::filesystem::path("../shared");
  std::error_code ec;
  if (std::filesystem::is_directory(root / "data", ec)) return root / "data";
  return std::nullopt;
}

}  // namespace semfuse::test
