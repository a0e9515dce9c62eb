// One error type for every bad input: the message names the file, field and value.
#pragma once
#include <stdexcept>
#include <string>

namespace slc {
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};
}  // namespace slc
