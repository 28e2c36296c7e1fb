#include "core/vulkan/segmented_sort.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "core/error.hpp"
#include "core/segment.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "sort_classes.spv.h"
#include "sort_subgroup.spv.h"
#include "sort_subgroup_w16.spv.h"
#include "sort_subgroup_w32.spv.h"
#include "sort_subgroup_w64.spv.h"
#include "sort_thread.spv.h"
#include "sort_workgroup.spv.h"

namespace strata {

namespace {

struct RunsPush {
  uint32_t count;
};
struct ThreadPush {
  uint32_t count, loop_budget, shift_factor;
};
struct ClassesPush {
  uint32_t list_count, thread_max, subgroup_max, workgroup_max, chunk, capacity[3], mode;
};
// sort_classes.comp's load: entries and segments of each table, lists of each class, global lists to merge.
constexpr uint32_t kLoadFields = 11;
// Without a loop limit, the shifts the thread class may spend on a list, per segment, before it hands the
// list on: what a far-from-ordered list can waste there.
constexpr uint32_t kShiftFactor = 16;

constexpr const char* kClassNames[kClassCount] = {"thread", "subgroup", "workgroup", "global"};

}  // namespace

SubgroupPlan plan_subgroup_class(const SubgroupOffer& offer, uint32_t asked) {
  constexpr uint32_t kLocal = ComputeKernel::kLocalSize;
  if (!offer.shuffle) return {};
  uint32_t required = asked;
  // Subgroups that may be wider than a workgroup (128 lanes) cannot all be full in one of 64 invocations,
  // and a driver may run it as one partial subgroup: where a size can be required, the widest one that a
  // workgroup holds.
  if (!required && offer.max_size > kLocal)
    for (uint32_t size : offer.requirable)
      if (size <= kLocal) required = size;
  const uint32_t width = required ? required : offer.size;
  if (width == 0 || width > kLocal) return {};
  // Full subgroups where the device can promise them (the network needs every lane): Vulkan asks the
  // workgroup to be a whole number of the required size, or of the most a driver may choose.
  const bool full = offer.full && kLocal % (required ? required : offer.max_size) == 0;
  return {width, required, required ? required : offer.min_size, full};
}

SegmentedSort::SegmentedSort(const VulkanContext& ctx, uint32_t emulate_width, uint32_t subgroup_size)
    : ctx_(ctx), plan_(ctx), merger_(ctx), timer_(ctx, 2) {
  thread_ = std::make_unique<ComputeKernel>(ctx, sort_thread_spv, 4, sizeof(ThreadPush), "sort_thread");
  workgroup_ = std::make_unique<ComputeKernel>(ctx, sort_workgroup_spv, 2, sizeof(RunsPush), "sort_workgroup");
  classes_ = std::make_unique<ComputeKernel>(ctx, sort_classes_spv, 6, sizeof(ClassesPush), "sort_classes");
  if (emulate_width) {
    std::span<const uint32_t> spv;
    if (emulate_width == 16) spv = sort_subgroup_w16_spv;
    else if (emulate_width == 32) spv = sort_subgroup_w32_spv;
    else if (emulate_width == 64) spv = sort_subgroup_w64_spv;
    else throw Error("internal: the subgroup class is emulated at widths 16, 32 and 64 only");
    subgroup_ = std::make_unique<ComputeKernel>(ctx, spv, 2, sizeof(RunsPush), "sort_subgroup (emulated)");
    subgroup_capacity_ = emulate_width * kPerLane;
    emulated_width_ = width_ = emulate_width;
  } else if (const SubgroupPlan plan = plan_subgroup_class({ctx.subgroup_size(), ctx.min_subgroup_size(), ctx.max_subgroup_size(),
                                                             ctx.required_subgroup_sizes(), ctx.full_subgroups(), ctx.subgroup_shuffle()},
                                                            subgroup_size);
             plan.width) {
    subgroup_ = std::make_unique<ComputeKernel>(ctx, sort_subgroup_spv, 2, sizeof(RunsPush), "sort_subgroup",
                                                SubgroupRequest{plan.required, plan.full});
    subgroup_capacity_ = plan.capacity_width * kPerLane;
    required_width_ = plan.required;
    width_ = plan.width;
  } else if (subgroup_size) {
    throw Error("internal: subgroups of " + std::to_string(subgroup_size) + " asked of a device whose subgroup class cannot run");
  }
  set_bounds({32, subgroup_capacity_, kWorkgroupCapacity});
}

SegmentedSort::~SegmentedSort() = default;

uint32_t SegmentedSort::thread_capacity() const {
  // An invocation spends two loop steps a segment besides its shifts (sort_thread.comp); a list it cannot
  // finish within the budget goes to its length's class, so the capacity is what leaves room for shifts.
  const uint64_t budget = ctx_.loop_budget();
  if (budget == UINT64_MAX) return uint32_t{1} << 16;
  return static_cast<uint32_t>(std::min<uint64_t>((budget - 8) / 4, uint32_t{1} << 16));
}

void SegmentedSort::set_bounds(const ClassBounds& b) {
  bounds_.thread = std::min(b.thread, thread_capacity());
  bounds_.subgroup = subgroup_ ? std::min(b.subgroup, subgroup_capacity_) : 0;
  bounds_.workgroup = std::min(b.workgroup, kWorkgroupCapacity);
}

SortClass SegmentedSort::class_of(std::size_t n) const {
  if (n <= bounds_.thread) return kThreadClass;
  if (n <= bounds_.subgroup) return kSubgroupClass;
  if (n <= bounds_.workgroup) return kWorkgroupClass;
  return kGlobalClass;
}

SortClass SegmentedSort::class_without_thread(std::size_t n) const {
  if (n <= bounds_.subgroup) return kSubgroupClass;
  if (n <= bounds_.workgroup) return kWorkgroupClass;
  return kGlobalClass;
}

void SegmentedSort::sort(const Batch& batch, GpuSortStats& stats) {
  // How many entries each class table gets, counted on the device from its offsets, then the tables
  // built there (sort_classes.comp, and ListPlan the global class's long lists), so no list size is read
  // on the host and no table crosses from it.
  const DeviceLists& dev = *batch.device;
  const uint32_t chunk = chunk_length();
  const uint32_t lists = dev.list_count();
  ensure_capacity(ctx_, load_, kLoadFields * sizeof(uint32_t), "class loads");
  // Bound by the count, written only once sized.
  ensure_capacity(ctx_, thread_runs_, sizeof(glm::uvec2), "thread-class run table");
  ensure_capacity(ctx_, subgroup_runs_, sizeof(glm::uvec2), "subgroup-class run table");
  ensure_capacity(ctx_, workgroup_runs_, sizeof(glm::uvec2), "workgroup-class run table");
  ensure_capacity(ctx_, filled_, 4 * sizeof(uint32_t), "class table fill counters");
  const ClassesPush count{lists, bounds_.thread, bounds_.subgroup, bounds_.workgroup, chunk, {0, 0, 0}, 0};
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    vkCmdFillBuffer(cmd, load_.handle(), 0, kLoadFields * sizeof(uint32_t), 0);
    compute_barrier(cmd);
    if (lists > 0) {
      classes_->dispatch(cmd, {&dev.offsets(), &thread_runs_, &subgroup_runs_, &workgroup_runs_, &filled_, &load_}, &count, lists,
                         Traffic{(uint64_t{lists} + 1) * sizeof(uint32_t), kLoadFields * sizeof(uint32_t)});
      ++stats.dispatches;
    }
    compute_barrier(cmd);
    timer_.write(cmd, 1);
  });
  stats.device_seconds += timer_.seconds(0, 1);
  uint32_t found[kLoadFields] = {};
  download(ctx_, load_, 0, found, sizeof found);
  ClassLoad load;
  for (int c = 0; c < 3; ++c) load.runs[c] = found[c], load.segments[c] = found[3 + c];
  for (int c = 0; c < kClassCount; ++c) counts_[c] += found[6 + c];
  // The lists to merge: the global class's (past every other class's bound) longer than a chunk, which the
  // workgroup class sorted in chunks.
  const bool merges = found[10] > 0;
  const uint32_t global_above = std::max({bounds_.thread, bounds_.subgroup, bounds_.workgroup});
  const ListPlanShape global = merges ? plan_.measure(dev, chunk, global_above, RunMerger::span_for(chunk), false, stats) : ListPlanShape{};
  const uint64_t runs = load.runs[0] + load.runs[1] + load.runs[2];
  if (runs == 0) return;
  ensure_capacity(ctx_, thread_runs_, std::max<uint64_t>(1, load.runs[kThreadClass]) * sizeof(glm::uvec2), "thread-class run table");
  ensure_capacity(ctx_, subgroup_runs_, std::max<uint64_t>(1, load.runs[kSubgroupClass]) * sizeof(glm::uvec2), "subgroup-class run table");
  ensure_capacity(ctx_, workgroup_runs_, std::max<uint64_t>(1, load.runs[kWorkgroupClass]) * sizeof(glm::uvec2), "workgroup-class run table");
  ensure_capacity(ctx_, failed_, std::max<uint64_t>(1, load.runs[kThreadClass]) * sizeof(glm::uvec2), "thread-class hand-back list");
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    vkCmdFillBuffer(cmd, filled_.handle(), 0, 4 * sizeof(uint32_t), 0);
    compute_barrier(cmd);
    const ClassesPush p{lists, bounds_.thread, bounds_.subgroup, bounds_.workgroup, chunk,
                        {static_cast<uint32_t>(load.runs[0]), static_cast<uint32_t>(load.runs[1]), static_cast<uint32_t>(load.runs[2])}, 1};
    classes_->dispatch(cmd, {&dev.offsets(), &thread_runs_, &subgroup_runs_, &workgroup_runs_, &filled_, &load_}, &p, p.list_count,
                       Traffic{(uint64_t{p.list_count} + 1) * sizeof(uint32_t), runs * sizeof(glm::uvec2)});
    ++stats.dispatches;
    if (global.long_lists > 0) plan_.record(cmd, dev, global, stats);
    compute_barrier(cmd);
    record_classes(cmd, load, dev, stats);
    timer_.write(cmd, 1);
  });
  // What the device put in each table must be what its count found (a table's writes past that were
  // dropped); then the thread class's hand-backs (lists too far from ordered for its budget) go on to their
  // length's class.
  uint32_t filled[4] = {0, 0, 0, 0};
  download(ctx_, filled_, 0, filled, sizeof filled);
  for (int c = 0; c < 3; ++c)
    if (filled[c] != load.runs[c])
      throw Error(std::string("internal: the device's ") + kClassNames[c] + "-class table got " + std::to_string(filled[c]) +
                  " lists where its count found " + std::to_string(load.runs[c]));
  finish(load, global, dev, stats);
  const uint32_t failed_count = filled[3];
  if (failed_count == 0) return;
  std::vector<glm::uvec2> failed(failed_count);
  download(ctx_, failed_, 0, failed.data(), failed.size() * sizeof(glm::uvec2));
  handed_on_ += failed_count;
  submit_again(failed, dev, stats);
}

uint32_t SegmentedSort::chunk_length() const { return bounds_.workgroup >= 2 ? bounds_.workgroup : kWorkgroupCapacity; }

void SegmentedSort::record_classes(VkCommandBuffer cmd, const ClassLoad& load, const DeviceLists& dev, GpuSortStats& stats) {
  const uint32_t width = width_;
  // The classes sort disjoint lists: one barrier after all three.
  auto traffic = [](uint64_t n) { return Traffic{n * sizeof(Segment), n * sizeof(Segment)}; };
  if (load.runs[kThreadClass] > 0) {
    const uint64_t budget = ctx_.loop_budget();
    const ThreadPush p{static_cast<uint32_t>(load.runs[kThreadClass]), budget > UINT32_MAX ? UINT32_MAX : uint32_t(budget), kShiftFactor};
    thread_->dispatch(cmd, {&dev.segments(), &thread_runs_, &failed_, &filled_}, &p, p.count, traffic(load.segments[kThreadClass]));
    ++stats.dispatches;
  }
  if (load.runs[kSubgroupClass] > 0) {
    const RunsPush p{static_cast<uint32_t>(load.runs[kSubgroupClass])};
    const uint64_t per_group = ComputeKernel::kLocalSize / width;
    subgroup_->dispatch(cmd, {&dev.segments(), &subgroup_runs_}, &p, (p.count + per_group - 1) / per_group * ComputeKernel::kLocalSize,
                        traffic(load.segments[kSubgroupClass]));
    ++stats.dispatches;
  }
  if (load.runs[kWorkgroupClass] > 0) {
    const RunsPush p{static_cast<uint32_t>(load.runs[kWorkgroupClass])};
    workgroup_->dispatch(cmd, {&dev.segments(), &workgroup_runs_}, &p, uint64_t{p.count} * ComputeKernel::kLocalSize,
                         traffic(load.segments[kWorkgroupClass]));
    ++stats.dispatches;
  }
  compute_barrier(cmd);
}

void SegmentedSort::finish(const ClassLoad& load, const ListPlanShape& global, const DeviceLists& dev, GpuSortStats& stats) {
  stats.device_seconds += timer_.seconds(0, 1);
  ++stats.passes;
  stats.elements += load.segments[0] + load.segments[1] + load.segments[2];
  merger_.merge(plan_, global, global.chunk, dev, stats);
}

void SegmentedSort::submit_again(const std::vector<glm::uvec2>& handed_back, const DeviceLists& dev, GpuSortStats& stats) {
  // Few lists, as a rule: their tables go up from the host.
  const uint32_t chunk = chunk_length();
  ClassLoad load;
  std::vector<glm::uvec2> runs[3];
  std::vector<uint32_t> global_counts, global_firsts;
  for (const glm::uvec2& r : handed_back) {
    const SortClass c = class_without_thread(r.y);
    if (c == kGlobalClass) {
      for (uint32_t k = 0; k < r.y; k += chunk) runs[kWorkgroupClass].emplace_back(r.x + k, std::min(chunk, r.y - k));
      if (r.y > chunk) global_counts.push_back(r.y), global_firsts.push_back(r.x);
    } else {
      runs[c].push_back(r);
    }
    load.segments[c == kGlobalClass ? kWorkgroupClass : c] += r.y;
  }
  for (int c = 0; c < 3; ++c) load.runs[c] = runs[c].size();
  upload_array<glm::uvec2>(ctx_, subgroup_runs_, runs[kSubgroupClass], "subgroup-class run table");
  upload_array<glm::uvec2>(ctx_, workgroup_runs_, runs[kWorkgroupClass], "workgroup-class run table");
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    record_classes(cmd, load, dev, stats);
    timer_.write(cmd, 1);
  });
  finish(load, plan_.upload_long_lists(global_counts, global_firsts, chunk, RunMerger::span_for(chunk)), dev, stats);
}

void SegmentedSort::measure() {
  // One measurement a device (and emulated width) a process: every sorter made on it after the first
  // takes its bounds.
  static std::mutex cache_mutex;
  static std::map<std::string, std::pair<ClassBounds, nlohmann::json>> cache;
  const std::string key =
      ctx_.describe()["name"].get<std::string>() + "/" + std::to_string(emulated_width_) + "/" + std::to_string(required_width_) +
      "/" + std::to_string(ctx_.limits().maxStorageBufferRange);
  {
    std::lock_guard lock(cache_mutex);
    if (auto it = cache.find(key); it != cache.end()) {
      set_bounds(it->second.first);
      measured_ = it->second.second;
      return;
    }
  }
  measure_now(nullptr);
  std::lock_guard lock(cache_mutex);
  cache[key] = {bounds_, measured_};
}

void SegmentedSort::measure_on(const Batch& sample) { measure_now(&sample); }

void SegmentedSort::measure_now(const Batch* sample) {
  // A ladder of lengths; at each, lists no longer than it (and longer than the rung below): the sample's
  // own where it has some (up to 32768 segments), as they came, else random ones of that length (the
  // insertion class's worst case). Each class that holds them is timed on the same copy twice (the first
  // run also compiles the shaders); a class's bound is the longest rung at which it is the fastest of the
  // classes that hold it.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  DeviceLists dev(ctx_);
  nlohmann::json timings = nlohmann::json::object();
  // The workgroup class takes what the two before it leave, up to its capacity (then global).
  ClassBounds found{0, 0, kWorkgroupCapacity};
  bool thread_leads = true, subgroup_leads = subgroup_ != nullptr;
  // Powers of two, and each class's capacity, so that a class that wins up to its limit gets all of it.
  std::vector<uint32_t> lengths;
  for (uint32_t len = 16; len <= std::max(kWorkgroupCapacity, thread_capacity()); len *= 2) lengths.push_back(len);
  lengths.push_back(thread_capacity());
  if (subgroup_) lengths.push_back(subgroup_capacity_);
  std::sort(lengths.begin(), lengths.end());
  lengths.erase(std::unique(lengths.begin(), lengths.end()), lengths.end());
  // The sample's lists as they came. A batch whose segments live on the device alone (a frame projected
  // there) comes to the host once, for this measurement.
  std::vector<Segment> fetched;
  if (sample && sample->device && sample->lists->segments.size() < sample->segment_end) {
    fetched.resize(sample->segment_count());
    if (!fetched.empty()) download(ctx_, sample->device->segments(), 0, fetched.data(), fetched.size() * sizeof(Segment));
  }
  auto sample_list = [&](std::size_t i) -> std::span<const Segment> {
    if (fetched.empty()) return sample->lists->list(i);
    return {fetched.data() + (sample->lists->offsets[i] - sample->segment_begin), sample->lists->list_size(i)};
  };
  uint32_t below = 1;
  std::size_t real_rungs = 0;
  const uint64_t handed_on = handed_on_;
  for (uint32_t len : lengths) {
    // A list longer than a batch holds can come in no frame on this device (a storage-buffer range made
    // small, for tests): nothing to time.
    if (len > DeviceLists::max_segments(ctx_)) break;
    std::vector<uint32_t> picked;
    uint64_t picked_segments = 0;
    if (sample)
      for (std::size_t i = sample->list_begin; i < sample->list_end && picked_segments < 32768; ++i) {
        const std::size_t n = sample->lists->list_size(i);
        if (n > below && n <= len) picked.push_back(static_cast<uint32_t>(i)), picked_segments += n;
      }
    below = len;
    SegmentLists original;
    if (!picked.empty()) {
      std::vector<uint32_t> counts;
      for (uint32_t i : picked) counts.push_back(static_cast<uint32_t>(sample->lists->list_size(i)));
      original.allocate(TileLayout(1, static_cast<int>(counts.size()), 1, 1), counts);
      for (std::size_t k = 0; k < picked.size(); ++k) {
        const auto from = sample_list(picked[k]);
        std::copy(from.begin(), from.end(), original.list(k).begin());
      }
      ++real_rungs;
    } else {
      const uint32_t lists_n = std::max<uint32_t>(64, 32768 / len);
      original.allocate(TileLayout(1, static_cast<int>(lists_n), 1, 1), std::vector<uint32_t>(lists_n, len));
      for (auto& s : original.segments) s = {u(rng), std::abs(u(rng)), u(rng), u(rng)};
    }
    // With a sample, only the rungs its own lists fill decide; without one, every rung does.
    if (sample && picked.empty()) continue;
    double best[3] = {INFINITY, INFINITY, INFINITY};
    for (int c = 0; c < 3; ++c) {
      // Past the workgroup class's capacity its column is the global class (its chunks, merged).
      const uint32_t cap = c == kThreadClass ? thread_capacity() : c == kSubgroupClass ? (subgroup_ ? subgroup_capacity_ : 0) : UINT32_MAX;
      if (len > cap) continue;
      ClassBounds only{0, 0, 0};
      (c == kThreadClass ? only.thread : c == kSubgroupClass ? only.subgroup : only.workgroup) =
          c == kWorkgroupClass ? std::min(len, kWorkgroupCapacity) : len;
      const ClassBounds saved = bounds_;
      bounds_ = only;
      for (int rep = 0; rep < 2; ++rep) {
        SegmentLists lists = original;
        std::vector<Batch> batches = plan_batches(lists, DeviceLists::max_segments(ctx_));
        GpuSortStats s;
        for (Batch& b : batches) {
          b.device = &dev;
          dev.upload(b);
          sort(b, s);
        }
        best[c] = std::min(best[c], s.device_seconds);
      }
      bounds_ = saved;
    }
    counts_ = {};
    nlohmann::json row = nlohmann::json::object();
    for (int c = 0; c < 3; ++c)
      if (std::isfinite(best[c])) row[kClassNames[c]] = best[c];
    row["lists"] = picked.empty() ? "random" : "sample";
    timings[std::to_string(len)] = row;
    thread_leads = thread_leads && best[kThreadClass] <= std::min(best[kSubgroupClass], best[kWorkgroupClass]);
    if (thread_leads) found.thread = len;
    subgroup_leads = subgroup_leads && best[kSubgroupClass] <= best[kWorkgroupClass];
    if (subgroup_leads) found.subgroup = len;
  }
  set_bounds(found);
  handed_on_ = handed_on;
  measured_ = {{"seconds_per_length", timings},
               {"lists", sample ? "the first batch's own lists at " + std::to_string(real_rungs) + " rungs, random ones elsewhere"
                                : std::string("random order, 32768 segments (64 lists at least) per length")}};
}

nlohmann::json SegmentedSort::report() const {
  nlohmann::json per = nlohmann::json::object();
  for (int c = 0; c < kClassCount; ++c) per[kClassNames[c]] = counts_[c];
  return {{"bounds", {{"thread", bounds_.thread}, {"subgroup", bounds_.subgroup}, {"workgroup", bounds_.workgroup}}},
          {"capacity", {{"thread", thread_capacity()}, {"subgroup", subgroup_capacity_}, {"workgroup", kWorkgroupCapacity}}},
          {"subgroup_width", width_},
          {"subgroup_emulated", emulated_width_ != 0},
          {"subgroup_size_required", required_width_ != 0},
          {"measured", measured_},
          {"lists_per_class", per},
          {"handed_on_by_thread_class", handed_on_}};
}

}  // namespace strata
