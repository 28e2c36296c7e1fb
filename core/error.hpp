#pragma once
#include <stdexcept>
#include <string>

namespace strata {

// Every user-facing failure (bad file, bad config, a method's documented limit) is an Error whose
// message names the thing at fault; the CLI prints it as one line and exits non-zero.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace strata
