#pragma once
// A file written through a large buffer flushed in blocks, so that writing a big mesh costs neither a
// stream call per number nor a copy of the whole file in memory. Binary numbers go out byte by byte in the
// order the format says, whatever the host's.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace strata {

class BufferedOutput {
 public:
  // Throws Error naming the file (and the system's reason) when it cannot be opened.
  explicit BufferedOutput(const std::filesystem::path& path);

  void text(std::string_view s) {
    buf_.append(s);
    maybe_flush();
  }
  void separator(char c) {
    buf_.push_back(c);
    maybe_flush();
  }
  void value(std::uint64_t v);
  // Shortest form that reads back to the same float, which is what makes ASCII round trips exact.
  void value(float v);

  void big_endian(std::uint64_t v, int bytes) {
    for (int i = bytes - 1; i >= 0; --i) buf_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
    maybe_flush();
  }
  void little_endian(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) buf_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
    maybe_flush();
  }

  // Flushes and closes; throws Error if any write failed.
  void finish();

 private:
  static constexpr std::size_t kFlushAt = std::size_t{1} << 20;
  void maybe_flush() {
    if (buf_.size() >= kFlushAt) flush();
  }
  void flush();

  std::string path_;
  std::ofstream out_;
  std::string buf_;
};

}  // namespace strata
