// The truth: each list put in visibility order here, whatever sorter ran, then DESIGN.md's integral
// evaluated in double precision (optical_model.cpp). Every other method is measured against it.
#include <algorithm>
#include <vector>

#include "core/compositor.hpp"
#include "core/optical_model.hpp"
#include "core/parallel_for.hpp"

namespace strata {
namespace {

class ReferenceCompositor final : public Compositor {
 public:
  explicit ReferenceCompositor(const ModuleParams& p) : threads_(static_cast<int>(p.integer("threads"))) {}

  Residence residence() const override { return Residence::host; }
  void begin_frame(const TransferFunction& tf) override { tf_ = &tf; }

  void composite(const Batch& batch, std::span<glm::vec4> rgba) override {
    const SegmentLists& lists = *batch.lists;
    parallel_for(batch.list_count(), threads_, 256, [&](std::size_t b, std::size_t e) {
      std::vector<Segment> sorted;
      for (std::size_t k = b; k < e; ++k) {
        auto l = lists.list(batch.list_begin + k);
        sorted.assign(l.begin(), l.end());
        std::sort(sorted.begin(), sorted.end(), visibility_before);
        rgba[k] = glm::vec4(composite_list(*tf_, sorted));
      }
    });
  }

  nlohmann::json report() const override { return {{"threads", threads_}, {"precision", "double"}}; }

 private:
  int threads_;
  const TransferFunction* tf_ = nullptr;
};

[[maybe_unused]] const bool registered = CompositorRegistry::instance().add(
    {"reference",
     "CPU, double precision: sorts each list itself and integrates exactly (split at control points); the truth",
     {{"threads", int64_t{0}, "worker threads; 0 = all cores", {}, 0.0, 1024.0}},
     [](const ModuleEnv& env) { return std::make_unique<ReferenceCompositor>(env.params); }});

}  // namespace
}  // namespace strata
