// Pre-integrated compositing after Moreland & Angel (2004) on Vulkan: the transfer-function-independent
// table Ψ(τ_a·ℓ, τ_b·ℓ), built once in double precision, replaces the quadrature of `exact`; segments are
// still split at control points, so the table's resolution (`table_size`²) is the method's only error.
#include "compositors/piecewise_gpu.hpp"
#include "compositors/piecewise_light.hpp"
#include "core/error.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "preintegrated_composite.spv.h"

namespace strata {
namespace {

class PreintegratedCompositor final : public PiecewiseGpuCompositor {
 public:
  PreintegratedCompositor(const ModuleParams& p, VulkanContext& ctx)
      : PiecewiseGpuCompositor(ctx, preintegrated_composite_spv, 6, "preintegrated_composite", 4),
        size_(static_cast<uint32_t>(p.integer("table_size"))),
        table_(ctx, uint64_t{size_} * size_ * sizeof(float), "pre-integration table") {
    // Axes: depth d = g / (1 − g) for g = i / (n − 1); the last row and column are infinitely deep.
    std::vector<float> t(std::size_t{size_} * size_);
    auto depth = [&](uint32_t i) { return i + 1 == size_ ? INFINITY : double(i) / (size_ - 1 - i); };
    for (uint32_t j = 0; j < size_; ++j)
      for (uint32_t i = 0; i < size_; ++i) {
        const double da = depth(i), db = depth(j);
        // With either end infinitely dense, no light gets past the entry: Ψ = 0.
        const double v = std::isinf(da) || std::isinf(db) ? 0.0 : psi_gl<double>(da, 0.5 * (db - da), 4096, 60.0);
        t[j * size_ + i] = static_cast<float>(v);
      }
    upload(ctx, table_, 0, t.data(), t.size() * sizeof(float));
  }

 protected:
  std::vector<const Buffer*> extra_buffers() const override { return {&table_}; }
  uint32_t extra_push() const override { return size_; }

 public:
  nlohmann::json report() const override {
    nlohmann::json j = PiecewiseGpuCompositor::report();
    j["table_size"] = size_;
    return j;
  }

 private:
  uint32_t size_;
  Buffer table_;
};

[[maybe_unused]] const bool registered = CompositorRegistry::instance().add(
    {"preintegrated",
     "Vulkan: Moreland & Angel's partial pre-integration table Ψ (independent of the transfer function), "
     "segments split at control points",
     {{"table_size", int64_t{256}, "entries per axis of the Ψ table", {}, 4.0, 4096.0}},
     [](const ModuleEnv& env) { return std::make_unique<PreintegratedCompositor>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
