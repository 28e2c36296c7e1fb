#pragma once
// Host ↔ device copies of a kernel's buffer, as the memory mode asks (device_memory.hpp): in mapped mode a
// memcpy in place; in staged mode through the context's staging buffer and copy commands, a piece at a
// time, with the barriers that order them against the kernels before and after. Every byte is counted
// in the context's work counters.
#include <cstddef>
#include <functional>
#include <span>

#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

class VulkanContext;

// `bytes` from `src` into `dst` at `offset`.
void upload(const VulkanContext& ctx, const Buffer& dst, std::size_t offset, const void* src, std::size_t bytes);
// The same with the data written by `fill(out, at, n)` (bytes [at, at + n) of it, to `out`) straight into
// the mapped buffer or the staging buffer, in pieces of whole `unit`s: a copy that gathers from elsewhere
// is then the only copy.
void upload(const VulkanContext& ctx, const Buffer& dst, std::size_t offset, std::size_t bytes, std::size_t unit,
            const std::function<void(void* out, std::size_t at, std::size_t n)>& fill);
// `bytes` of `src` from `offset` into `dst`.
void download(const VulkanContext& ctx, const Buffer& src, std::size_t offset, void* dst, std::size_t bytes);

// An array into `buffer` from its start, the buffer grown to fit first.
template <class T>
void upload_array(const VulkanContext& ctx, Buffer& buffer, std::span<const T> data, const char* what) {
  ensure_capacity(ctx, buffer, data.size_bytes(), what);
  upload(ctx, buffer, 0, data.data(), data.size_bytes());
}

}  // namespace strata
