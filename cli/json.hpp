#pragma once
// Small JSON helpers shared by the subcommands that print JSON.
#include <cmath>
#include <string>

#include <fmt/format.h>

namespace snapmc::cli {

/// A JSON string literal (quotes, backslashes and control characters escaped).
inline std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\t': o += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20)
          o += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
        else
          o += c;
    }
  }
  return o + "\"";
}

/// A JSON number with round-trip precision, or null for NaN/Inf.
inline std::string json_number(double x) { return std::isfinite(x) ? fmt::format("{}", x) : "null"; }

}  // namespace snapmc::cli
