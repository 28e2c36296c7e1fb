#include "projectors/cell_order.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <utility>

#include "core/buffer_allocator.hpp"
#include "core/error.hpp"
#include "core/parallel_for.hpp"

namespace strata {

CellOrder parse_cell_order(const std::string& name) {
  if (name == "incoming") return CellOrder::incoming;
  if (name == "centroid") return CellOrder::centroid;
  throw Error("order = \"" + name + "\" is unknown (valid: incoming, centroid)");
}

const char* to_string(CellOrder order) { return order == CellOrder::centroid ? "centroid" : "incoming"; }

std::vector<uint32_t> cell_order(const Mesh& mesh, const Camera& camera, CellOrder order, int threads) {
  if (order == CellOrder::incoming) return {};
  const std::size_t n = mesh.tets.size();
  // Each cell as (key << 32 | index), the key decreasing depth as an increasing unsigned integer; then an
  // LSD radix sort on the key (stable, 4 passes of 8 bits): linear in the cells, which matters at 10^7
  // cells per frame. Every pass splits the cells into the same chunks whatever the thread count, and a
  // chunk's cells of one digit go after those of the chunks before it, so the order is the same too.
  constexpr std::size_t kGrain = std::size_t{1} << 16;
  std::vector<uint64_t, BufferAllocator<uint64_t>> a(n), b(n);
  parallel_for(n, threads, kGrain, [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      const glm::uvec4 t = mesh.tets[c];
      glm::dvec3 centroid(0.0);
      for (int k = 0; k < 4; ++k) centroid += glm::dvec3(mesh.positions[t[k]]);
      const float depth = static_cast<float>(camera.depth(0.25 * centroid)) + 0.0f;
      uint32_t bits;
      std::memcpy(&bits, &depth, sizeof bits);
      const uint32_t ascending = (bits & 0x80000000u) ? ~bits : (bits | 0x80000000u);
      a[c] = static_cast<uint64_t>(~ascending) << 32 | c;
    }
  });
  const std::size_t chunks = (n + kGrain - 1) / kGrain;
  std::vector<std::array<std::size_t, 256>> place(chunks);
  // parallel_for hands out whole chunks, or on one thread the whole range at once: go chunk by chunk.
  auto for_chunks = [&](std::size_t begin, std::size_t end, auto&& f) {
    for (std::size_t from = begin; from < end; from += kGrain) f(place[from / kGrain], from, std::min(end, from + kGrain));
  };
  for (int shift = 32; shift < 64; shift += 8) {
    parallel_for(n, threads, kGrain, [&](std::size_t begin, std::size_t end) {
      for_chunks(begin, end, [&](std::array<std::size_t, 256>& count, std::size_t from, std::size_t to) {
        count.fill(0);
        for (std::size_t i = from; i < to; ++i) ++count[(a[i] >> shift) & 255u];
      });
    });
    std::size_t sum = 0;
    for (std::size_t d = 0; d < 256; ++d)
      for (std::array<std::size_t, 256>& count : place) sum += std::exchange(count[d], sum);
    parallel_for(n, threads, kGrain, [&](std::size_t begin, std::size_t end) {
      for_chunks(begin, end, [&](std::array<std::size_t, 256>& next, std::size_t from, std::size_t to) {
        for (std::size_t i = from; i < to; ++i) b[next[(a[i] >> shift) & 255u]++] = a[i];
      });
    });
    a.swap(b);
  }
  std::vector<uint32_t> visit(n);
  parallel_for(n, threads, kGrain, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) visit[i] = static_cast<uint32_t>(a[i]);
  });
  return visit;
}

}  // namespace strata
