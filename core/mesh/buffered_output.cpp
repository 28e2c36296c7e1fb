#include "core/mesh/buffered_output.hpp"

#include <cerrno>
#include <charconv>
#include <system_error>

#include "core/error.hpp"

namespace strata {

BufferedOutput::BufferedOutput(const std::filesystem::path& path) : path_(path.string()) {
  errno = 0;
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) {
    const int err = errno;
    throw Error(path_ + ": cannot open for writing" + (err ? " (" + std::generic_category().message(err) + ")" : std::string()));
  }
  buf_.reserve(kFlushAt + 64);
}

void BufferedOutput::value(std::uint64_t v) {
  char tmp[24];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
  buf_.append(tmp, r.ptr);
}

void BufferedOutput::value(float v) {
  char tmp[32];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
  buf_.append(tmp, r.ptr);
}

void BufferedOutput::finish() {
  flush();
  out_.close();
  if (!out_) throw Error(path_ + ": error while writing the file");
}

void BufferedOutput::flush() {
  out_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
  if (!out_) throw Error(path_ + ": error while writing the file");
  buf_.clear();
}

}  // namespace strata
