#pragma once
#include <span>

#include <glm/vec4.hpp>
#include <nlohmann/json.hpp>

#include "core/batch.hpp"
#include "core/registry.hpp"
#include "core/transfer_function.hpp"

namespace strata {

// Integrates each sorted list of a batch back to front with DESIGN.md's optical model, writing one
// premultiplied RGBA value per list.
class Compositor {
 public:
  static constexpr const char* kind = "compositor";
  virtual ~Compositor() = default;
  virtual Residence residence() const = 0;
  // True when it puts each list in visibility order itself (a fused sort-and-composite): the pipeline
  // then runs no sorter and reports the sort phase as 0.
  virtual bool sorts_lists() const { return false; }
  // True when composite() takes a batch whose segments are still to be gathered (batch.gather: an MPI
  // compositor's received shares) and copies each list out of it as it loads that list: the image stage
  // then makes no pass of its own over the batch.
  virtual bool gathers_lists() const { return false; }
  // Called once per frame before the first batch, with the frame's transfer function.
  virtual void begin_frame(const TransferFunction& tf) = 0;
  // Whether composite() reads the batch's list sizes on the host, as Sorter's; asked after begin_frame().
  virtual bool reads_list_sizes([[maybe_unused]] std::size_t longest) const { return true; }
  // `rgba` has one entry per list of the batch, in list order.
  virtual void composite(const Batch& batch, std::span<glm::vec4> rgba) = 0;
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
};

using CompositorRegistry = Registry<Compositor>;

}  // namespace strata
