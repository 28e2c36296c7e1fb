// Exact compositing on Vulkan in fp32: segments split at the transfer function's control points, each
// linear piece integrated in closed form up to one smooth integral (piecewise.glsl, exact_composite.comp).
#include "compositors/piecewise_gpu.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "exact_composite.spv.h"

namespace strata {
namespace {

class ExactCompositor final : public PiecewiseGpuCompositor {
 public:
  explicit ExactCompositor(VulkanContext& ctx) : PiecewiseGpuCompositor(ctx, exact_composite_spv, 5, "exact_composite", 32 * 2 + 8) {}
};

[[maybe_unused]] const bool registered = CompositorRegistry::instance().add(
    {"exact",
     "Vulkan, fp32: segments split at control points, each linear piece in closed form (error < 1e-5 per segment)",
     {},
     [](const ModuleEnv& env) { return std::make_unique<ExactCompositor>(*env.vulkan); },
     true});

}  // namespace
}  // namespace strata
