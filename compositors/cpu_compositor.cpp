// The native CPU path: lists composited on the host, threaded, `method = "sampled"` (Ns midpoint samples
// from a 1-D table, as the Vulkan `sampled`, in float or, with `precision = "fp64"`, in double: which
// tells a sampling error from a float accumulation error) or `"exact"` (exact_list.hpp, in double
// precision). With
// `fused = true` each list is put in visibility order right here, while it is in cache, whatever sorter
// is configured: the pipeline then skips the sorter, and the sort's time is part of `composite`.
#include <chrono>

#include "compositors/exact_list.hpp"
#include "compositors/piecewise_light.hpp"
#include "core/compositor.hpp"
#include "core/cpu_list_sort.hpp"
#include "core/list_gather.hpp"
#include "core/parallel_for.hpp"

namespace strata {
namespace {

class CpuCompositor final : public Compositor {
 public:
  explicit CpuCompositor(const ModuleParams& p)
      : exact_(p.text("method") == "exact"),
        fused_(p.flag("fused")),
        samples_(static_cast<int>(p.integer("samples"))),
        table_size_(static_cast<int>(p.integer("table_size"))),
        threads_(static_cast<int>(p.integer("threads"))),
        fp64_(p.text("precision") == "fp64") {}

  Residence residence() const override { return Residence::host; }
  bool sorts_lists() const override { return fused_; }
  // Fused, each list is copied in from the received shares just before it is sorted, so the copy, the
  // sort and the compositing meet the list in cache once.
  bool gathers_lists() const override { return fused_; }

  void begin_frame(const TransferFunction& tf) override {
    range_min_ = tf.range_min();
    const double span = tf.range_max() - tf.range_min();
    range_scale_ = span == 0.0 ? 0.0 : 1.0 / span;
    exact_table_ = std::make_unique<ExactTable>(tf, range_min_, range_scale_);
    table_.resize(table_size_);
    table64_.resize(table_size_);
    for (int i = 0; i < table_size_; ++i) {
      const TransferSample x = tf.at(double(i) / (table_size_ - 1));
      table_[i] = {float(x.r), float(x.g), float(x.b), float(x.tau)};
      table64_[i] = {x.r, x.g, x.b, x.tau};
    }
    seconds_ = 0.0;
  }

  void composite(const Batch& batch, std::span<glm::vec4> rgba) override {
    const auto start = std::chrono::steady_clock::now();
    SegmentLists& lists = *batch.lists;
    parallel_for(batch.list_count(), threads_, 256, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        auto l = lists.list(batch.list_begin + k);
        if (batch.gather) batch.gather->gather_list(batch.list_begin + k, l.data());
        if (fused_) sort_list_cpu(l);
        rgba[k] = exact_ ? composite_exact(*exact_table_, l) : fp64_ ? glm::vec4(sampled_list(l, table64_)) : sampled_list(l, table_);
      }
    });
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  nlohmann::json report() const override {
    return {{"method", exact_ ? "exact" : "sampled"}, {"fused", fused_}, {"seconds", seconds_}, {"threads", threads_},
            {"precision", fp64_ ? "fp64" : "fp32"}};
  }

 private:
  template <class V>
  V sampled_list(std::span<const Segment> l, const std::vector<V>& table) const {
    using T = typename V::value_type;
    V acc(T(0));
    const T n1 = T(table_size_ - 1), rmin = T(range_min_), rs = T(range_scale_);
    for (const Segment& s : l) {
      const T step = T(s.length) / T(samples_);
      for (int j = samples_ - 1; j >= 0; --j) {
        const T f = (T(j) + T(0.5)) / T(samples_);
        const T x = std::clamp((T(s.s_front) + (T(s.s_back) - T(s.s_front)) * f - rmin) * rs, T(0), T(1)) * n1;
        const int i = std::min(int(x), table_size_ - 2);
        const V ct = table[i] + (table[i + 1] - table[i]) * (x - T(i));
        const T alpha = opacity_of(ct.w * step);
        acc += alpha * (V(ct.r, ct.g, ct.b, T(1)) - acc);
      }
    }
    return acc;
  }

  bool exact_, fused_;
  int samples_, table_size_, threads_;
  bool fp64_;
  std::unique_ptr<ExactTable> exact_table_;
  std::vector<glm::vec4> table_;
  std::vector<glm::dvec4> table64_;
  double range_min_ = 0.0, range_scale_ = 0.0, seconds_ = 0.0;
};

[[maybe_unused]] const bool registered = CompositorRegistry::instance().add(
    {"cpu",
     "native CPU compositing, threaded: sampled (Ns from a table) or exact (double); fused = sort each list here",
     {{"method", std::string("exact"), "integration: Ns midpoint samples, or exact pieces", {"sampled", "exact"}},
      {"fused", false, "sort each list in visibility order here, in cache, and skip the configured sorter", {}},
      {"samples", int64_t{8}, "Ns for method = sampled", {}, 1.0, 4096.0},
      {"table_size", int64_t{1024}, "transfer-function table entries for method = sampled", {}, 2.0, double(1 << 20)},
      {"threads", int64_t{0}, "worker threads; 0 = all cores", {}, 0.0, 1024.0},
      {"precision", std::string("fp32"), "arithmetic of method = sampled (fp64 separates sampling error from float error)",
       {"fp32", "fp64"}}},
     [](const ModuleEnv& env) { return std::make_unique<CpuCompositor>(env.params); }});

}  // namespace
}  // namespace strata
