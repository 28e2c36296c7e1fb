#include "projection_driver.hpp"

namespace strata {

nlohmann::json ProjectionStats::to_json() const {
  nlohmann::json h = nlohmann::json::array();
  for (std::size_t b = 0; b < histogram.size(); ++b) {
    const std::size_t lo = b == 0 ? 0 : std::size_t{1} << (b - 1), hi = b == 0 ? 0 : (std::size_t{1} << b) - 1;
    h.push_back({{"min", lo}, {"max", hi}, {"lists", histogram[b]}});
  }
  return {{"segments", segments},   {"covered_pixels", covered_pixels}, {"longest_list", longest_list},
          {"list_lengths", h},      {"peak_bytes", peak_bytes},         {"threads", threads}};
}

}  // namespace strata
