#pragma once
// A user's value quoted in a message is cut to a readable length: a 10 MB string must not come
// back whole on the terminal. The cut falls on a UTF-8 character boundary.
#include <fmt/format.h>

#include <string>
#include <string_view>

namespace granite {

inline std::string clipped(std::string_view text, std::size_t most = 200) {
  if (text.size() <= most) return std::string(text);
  std::size_t end = most;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;  // not inside a character
  return fmt::format("{}... ({} bytes in all)", text.substr(0, end), text.size());
}

}  // namespace granite
