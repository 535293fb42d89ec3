#pragma once
// Text from a file, quoted in an error message. A message is one line of
// C string: a NUL byte in it ends it early (the rest of the message is
// lost), a line break splits it, other control bytes garble a terminal.
// printable() writes those bytes as \xNN (and a backslash as \\, so the
// escape reads back unambiguously); every other byte, UTF-8 included, is
// kept.

#include <string>
#include <string_view>

namespace semfuse::host {

std::string printable(std::string_view text);

}  // namespace semfuse::host
