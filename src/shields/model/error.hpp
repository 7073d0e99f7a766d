#pragma once
#include <stdexcept>
#include <string>

namespace shields {

// A user-facing error: bad input, unreadable file, corrupted checkpoint. The CLI prints the message
// and exits with status 2; nothing already written is touched.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace shields
