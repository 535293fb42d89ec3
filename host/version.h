#pragma once
namespace semfuse::host {
inline constexpr const char* kVersion = "0.1.0";
}  // namespace semfuse::host
