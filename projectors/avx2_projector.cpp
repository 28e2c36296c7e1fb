// The paper's §4.2 rasteriser with AVX2: eight pixels per step (span_projector.hpp, avx2_lanes.hpp). The
// projector refuses to run, with a clear message, on a CPU without AVX2.
#include "core/error.hpp"
#include "projectors/avx2_lanes.hpp"
#include "projectors/span_projector.hpp"

namespace strata {
namespace {

[[maybe_unused]] const bool registered = ProjectorRegistry::instance().add(
    {"avx2",
     "the paper's SIMD rasteriser with AVX2, 8 pixels per step (same coverage and values as sse)",
     projector_params(), [](const ModuleEnv& env) {
       __builtin_cpu_init();
       if (!__builtin_cpu_supports("avx2"))
         throw Error("render.projector (avx2): this CPU has no AVX2; use the sse or scalar projector");
       return std::make_unique<span::SpanProjector<Avx2Lanes>>(env.params);
     }});

}  // namespace
}  // namespace strata
