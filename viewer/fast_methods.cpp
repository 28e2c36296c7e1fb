#include "viewer/fast_methods.hpp"

namespace strata {

FastMethods fastest_exact_methods() {
  struct Rank {
    const char* projector;
    bool runs;
    const char* needs;
  };
  __builtin_cpu_init();
  const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
  const bool avx2 = __builtin_cpu_supports("avx2") != 0;
  const Rank ranking[] = {{"halfspace8", avx512, "AVX-512 F/VL/DQ"},
                          {"avx2", avx2, "AVX2"},
                          {"sse", __builtin_cpu_supports("sse4.1") != 0, "SSE4.1"},
                          {"scalar", true, "no SIMD"}};
  // halfspace (AVX2) ranks between avx2 and sse, but a CPU with AVX2 already runs avx2.
  const Rank* pick = &ranking[3];
  for (const Rank& r : ranking)
    if (r.runs) {
      pick = &r;
      break;
    }
  FastMethods m;
  m.render.insert("projector", pick->projector);
  m.render.insert("sorter", "cpu");
  m.render.insert("compositor", toml::table{{"name", "cpu"}, {"method", "exact"}, {"fused", true}});
  m.reason = std::string("fastest exact on this CPU (") + pick->needs + "): " + pick->projector + " + cpu compositor, fused exact";
  return m;
}

}  // namespace strata
