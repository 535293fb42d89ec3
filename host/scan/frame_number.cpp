#include "host/scan/frame_number.h"

#include <charconv>
#include <system_error>

#include "host/scan/scan_source.h"

namespace semfuse::host {

uint32_t frame_number_in_name(const std::string& digits, const std::string& file) {
  uint32_t number = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), number);
  if (ec != std::errc() || end != digits.data() + digits.size()) {
    throw ScanError(file + ": frame number " + digits + " is out of range (at most " +
                    std::to_string(UINT32_MAX) + ")");
  }
  return number;
}

}  // namespace semfuse::host
