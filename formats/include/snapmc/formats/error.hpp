#pragma once
/// \file error.hpp
/// The exception every reader and writer throws on bad input: its message names the file, the
/// line, element or field, and what was expected.

#include <stdexcept>
#include <string>

namespace snapmc::formats {

class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace snapmc::formats
