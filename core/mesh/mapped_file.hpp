#pragma once
// A file mapped read-only into memory, for the mesh readers: no copy of what may be gigabytes, and the
// pages already parsed can be handed back (release) so that a read's memory is the mesh it builds
// rather than the mesh plus the file.
#include <cstddef>
#include <filesystem>
#include <string_view>

namespace strata {

class MappedFile {
 public:
  // Throws Error naming the path when it cannot be opened or mapped.
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view bytes() const { return {data_, size_}; }
  // Drops the resident pages wholly inside [0, end): they are read again from the page cache if touched.
  void release_before(std::size_t end) const;
  // Drops the resident pages wholly inside `part` (a view into bytes(); others are ignored).
  void release(std::string_view part) const;

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  mutable std::size_t released_ = 0;
};

}  // namespace strata
