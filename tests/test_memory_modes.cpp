// The memory modes (render.memory, core/vulkan/device_memory.hpp): staged memory, where no buffer a kernel
// uses is mapped and every copy goes through staging, gives the same bits as mapped memory for every
// device sorter and compositor, under the validation layer's synchronisation checks; and the run record
// says which mode ran and what crossed between host and device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "core/config.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/vulkan/device_memory.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "tests/registered.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;
const std::string kData = STRATA_TEST_DATA_DIR;

struct Rendered {
  Image image;
  nlohmann::json record;
};

Rendered render(const std::string& text, const std::vector<std::string>& sets, MemoryMode mode) {
  toml::table t = toml::parse(text);
  for (const auto& s : sets) apply_override(t, s);
  Pipeline p(parse_scene(std::move(t), "."), &vulkan(mode));
  const FrameResult f = p.render(0);
  return {f.image, p.run_record(f)};
}

// A lattice with long lists (more than a kernel window on lavapipe for some), and a real mesh; batches
// small enough that one frame takes several.
std::vector<std::string> scenes() {
  const std::string img = "[image]\nwidth = 40\nheight = 36\n[render]\ntiles = [2, 2]\nbatch_segments = 4000\n";
  return {"[mesh]\ngenerate = \"lattice\"\ncells = 12\nfield = \"marschner_lobb\"\n" + img,
          "[mesh]\npath = \"" + kData + "/elbow.vtk\"\n" + img};
}

bool same_bits(const Image& a, const Image& b) {
  return a.pixels.size() == b.pixels.size() && std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(glm::vec4)) == 0;
}

TEST(MemoryMode, AutoMapsUnifiedMemoryAndStagesADiscreteGpusHeap) {
  VkPhysicalDeviceMemoryProperties unified{};
  unified.memoryHeapCount = 1;
  unified.memoryHeaps[0] = {2ull << 30, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT};
  unified.memoryTypeCount = 1;
  unified.memoryTypes[0] = {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT |
                                VK_MEMORY_PROPERTY_HOST_CACHED_BIT, 0};
  EXPECT_EQ(choose_memory_mode(unified, "auto").mode, MemoryMode::mapped);
  // The same heap host-visible but uncached: a discrete GPU's memory behind a resizable BAR, write-combined
  // across the bus. The kernels would read it at full speed, the host's reads would each cross the bus.
  VkPhysicalDeviceMemoryProperties rebar = unified;
  rebar.memoryHeaps[0] = {80ull << 30, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT};
  rebar.memoryTypes[0].propertyFlags &= ~VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
  const MemoryChoice bar = choose_memory_mode(rebar, "auto");
  EXPECT_EQ(bar.mode, MemoryMode::staged);
  EXPECT_NE(bar.reason.find("uncached"), std::string::npos) << bar.reason;
  EXPECT_EQ(choose_memory_mode(rebar, "mapped").mode, MemoryMode::mapped);
  // A discrete GPU: 80 GiB of device memory no host-visible type reaches, a 256 MiB BAR window, and host memory.
  VkPhysicalDeviceMemoryProperties discrete{};
  discrete.memoryHeapCount = 3;
  discrete.memoryHeaps[0] = {80ull << 30, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT};
  discrete.memoryHeaps[1] = {64ull << 30, 0};
  discrete.memoryHeaps[2] = {256ull << 20, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT};
  discrete.memoryTypeCount = 3;
  discrete.memoryTypes[0] = {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0};
  discrete.memoryTypes[1] = {VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT | VK_MEMORY_PROPERTY_HOST_CACHED_BIT, 1};
  discrete.memoryTypes[2] = {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 2};
  const MemoryChoice c = choose_memory_mode(discrete, "auto");
  EXPECT_EQ(c.mode, MemoryMode::staged);
  EXPECT_NE(c.reason.find("not host-visible"), std::string::npos) << c.reason;
  // Staged: kernels' buffers in the big device heap, staging in host memory (not the scarce BAR).
  EXPECT_EQ(pick_memory_type(discrete, 0b111, BufferRole::kernel, MemoryMode::staged), 0);
  EXPECT_EQ(pick_memory_type(discrete, 0b111, BufferRole::staging, MemoryMode::staged), 1);
  // Mapped on that device: host-visible device memory first, else host memory.
  EXPECT_EQ(pick_memory_type(discrete, 0b111, BufferRole::kernel, MemoryMode::mapped), 2);
  EXPECT_EQ(pick_memory_type(discrete, 0b011, BufferRole::kernel, MemoryMode::mapped), 1);
  EXPECT_EQ(pick_memory_type(discrete, 0b001, BufferRole::staging, MemoryMode::staged), -1);
  EXPECT_THROW(choose_memory_mode(unified, "pinned"), Error);
}

// The GPU tests' contexts start every kernel buffer as ones, as a discrete GPU's fresh memory holds
// what was there before (lavapipe's is often zero), so a kernel reading what nothing wrote shows it; a
// staging buffer the host fills is left as it comes.
class NewBuffers : public testing_support::VulkanTest {};
TEST_F(NewBuffers, StartAsOnesInBothModes) {
  for (MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged}) {
    const VulkanContext& ctx = vulkan(mode);
    ASSERT_TRUE(ctx.fills_new_buffers());
    const Buffer b(ctx, 4096 + 12, "test buffer");
    std::vector<uint32_t> back(b.size() / 4, 0);
    download(ctx, b, 0, back.data(), back.size() * 4);
    EXPECT_EQ(std::count(back.begin(), back.end(), 0xFFFFFFFFu), std::ptrdiff_t(back.size())) << to_string(mode);
  }
}

TEST(TransferQueue, ADedicatedCopyFamilyElseASecondComputeQueueElseTheComputeQueue) {
  auto family = [](VkQueueFlags flags, uint32_t count) {
    VkQueueFamilyProperties f{};
    f.queueFlags = flags, f.queueCount = count, f.timestampValidBits = 64;
    return f;
  };
  const VkQueueFlags all = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT | VK_QUEUE_TRANSFER_BIT;
  // An NVIDIA-like device: a universal family, a copy-engine family, a compute-only family.
  const std::vector<VkQueueFamilyProperties> nvidia = {family(all, 16), family(VK_QUEUE_TRANSFER_BIT, 2),
                                                       family(VK_QUEUE_COMPUTE_BIT | VK_QUEUE_TRANSFER_BIT, 8)};
  TransferQueueChoice c = choose_transfer_queue(nvidia, 0);
  EXPECT_EQ(c.family, 1u);
  EXPECT_EQ(c.index, 0u);
  EXPECT_TRUE(c.separate_family() && c.own_queue()) << c.kind;
  // No copy-only family: a second queue of the compute family, where it has two.
  const std::vector<VkQueueFamilyProperties> two = {family(all, 1), family(VK_QUEUE_COMPUTE_BIT | VK_QUEUE_TRANSFER_BIT, 4)};
  c = choose_transfer_queue(two, 1);
  EXPECT_EQ(c.family, 1u);
  EXPECT_EQ(c.index, 1u);
  EXPECT_TRUE(c.own_queue() && !c.separate_family()) << c.kind;
  // A copy-only family with no queues is no choice; lavapipe's one family of one queue shares it.
  const std::vector<VkQueueFamilyProperties> one = {family(all, 1), family(VK_QUEUE_TRANSFER_BIT, 0)};
  c = choose_transfer_queue(one, 0);
  EXPECT_EQ(c.family, 0u);
  EXPECT_EQ(c.index, 0u);
  EXPECT_FALSE(c.own_queue()) << c.kind;
  EXPECT_FALSE(choose_transfer_queue({family(all, 1)}, 0).own_queue());
}

class EveryDeviceSorter : public testing_support::VulkanTest, public testing::WithParamInterface<std::string> {};

// A frame of many batches uploads each next batch on another thread (and, staged, on the transfer queue
// with a timeline semaphore) while the device sorts and composites the one before: the images are the
// cpu sorter's bits for an exact sorter, the same bits with the overlap off for any, the same bytes cross,
// and the staged context's synchronisation checks stay silent.
TEST_P(EveryDeviceSorter, OverlappedUploadsGiveTheSameBits) {
  const bool exact = GetParam() != "kbuffer";
  for (const std::string& scene : scenes()) {
    std::vector<std::string> sets = {"render.sorter.name=" + GetParam(), "render.compositor=sampled", "render.batch_segments=1200"};
    if (GetParam() == "bucketed") sets.push_back("render.sorter.placement=\"device\"");
    std::vector<std::string> off = sets;
    off.push_back("render.overlap_uploads=false");
    // Unset, lavapipe (a CPU device) would leave it off.
    sets.push_back("render.overlap_uploads=true");
    const Rendered reference = render(scene, {"render.sorter=cpu", "render.compositor=sampled"}, MemoryMode::mapped);
    for (MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged}) {
      const Rendered on = render(scene, sets, mode), plain = render(scene, off, mode);
      ASSERT_GT(on.record["tiles"]["batches"].get<int>(), 2) << scene;
      EXPECT_EQ(on.record["work"]["uploads"]["overlapped_batches"].get<uint64_t>() + 1, on.record["tiles"]["batches"].get<uint64_t>());
      EXPECT_EQ(plain.record["work"]["uploads"]["overlapped_batches"].get<uint64_t>(), 0u);
      std::vector<std::string> unset = sets;
      unset.pop_back();
      const bool cpu_device = vulkan(mode).properties().deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
      EXPECT_EQ(render(scene, unset, mode).record["work"]["uploads"]["overlapped_batches"].get<uint64_t>() > 0, !cpu_device)
          << "unset, the overlap is on but for a CPU device";
      // lavapipe runs its one queue in order and the layer here checks no hazard across submissions, so
      // the kernels' wait on each overlapped batch's copies is counted: staged, one wait a batch.
      EXPECT_EQ(on.record["work"]["uploads"]["semaphore_waits"].get<uint64_t>(),
                mode == MemoryMode::staged ? on.record["work"]["uploads"]["overlapped_batches"].get<uint64_t>() : 0u);
      EXPECT_TRUE(same_bits(on.image, plain.image)) << scene << " " << to_string(mode);
      if (exact) {
        EXPECT_TRUE(same_bits(on.image, reference.image)) << scene << " " << to_string(mode);
      }
      EXPECT_EQ(on.record["stats"], plain.record["stats"]);
      EXPECT_EQ(on.record["work"]["phases"]["upload"]["host_to_device_bytes"], plain.record["work"]["phases"]["upload"]["host_to_device_bytes"]);
    }
  }
}

TEST_P(EveryDeviceSorter, StagedGivesMappedsBits) {
  for (const std::string& scene : scenes()) {
    std::vector<std::string> sets = {"render.sorter.name=" + GetParam(), "render.compositor=sampled"};
    if (GetParam() == "bucketed") sets.push_back("render.sorter.placement=\"device\"");
    const Rendered m = render(scene, sets, MemoryMode::mapped), s = render(scene, sets, MemoryMode::staged);
    EXPECT_TRUE(same_bits(m.image, s.image)) << scene;
    EXPECT_EQ(m.record["stats"], s.record["stats"]);
    EXPECT_EQ(m.record["work"]["memory"], "mapped");
    EXPECT_EQ(s.record["work"]["memory"], "staged");
    // The segments went up once per batch and the colours came back, in either mode.
    const auto& up = s.record["work"]["phases"]["upload"];
    EXPECT_GE(up["host_to_device_bytes"].get<uint64_t>(), s.record["stats"]["segments"].get<uint64_t>() * sizeof(Segment));
    EXPECT_EQ(s.record["work"]["phases"]["composite"]["device_to_host_bytes"].get<uint64_t>(), 40u * 36 * sizeof(glm::vec4));
    EXPECT_GT(s.record["work"]["phases"]["sort"]["dispatches"].get<uint64_t>(), 0u);
    EXPECT_EQ(up, m.record["work"]["phases"]["upload"]) << "the same bytes cross in either mode";
  }
}

std::vector<std::string> device_sorters() {
  std::vector<std::string> out;
  for (const auto& n : registered_names<Sorter>())
    if (SorterRegistry::instance().find(n).needs_vulkan || n == "bucketed") out.push_back(n);
  return out;
}
INSTANTIATE_TEST_SUITE_P(Registry, EveryDeviceSorter, testing::ValuesIn(device_sorters()),
                         [](const auto& info) { return info.param; });

class EveryDeviceCompositor : public testing_support::VulkanTest, public testing::WithParamInterface<std::string> {};

TEST_P(EveryDeviceCompositor, StagedGivesMappedsBits) {
  for (const std::string& scene : scenes()) {
    const std::vector<std::string> sets = {"render.sorter=cpu", "render.compositor=" + GetParam()};
    const Rendered m = render(scene, sets, MemoryMode::mapped), s = render(scene, sets, MemoryMode::staged);
    EXPECT_TRUE(same_bits(m.image, s.image)) << scene;
    EXPECT_EQ(s.record["work"]["memory"], "staged");
  }
}

std::vector<std::string> device_compositors() {
  std::vector<std::string> out;
  for (const auto& n : registered_names<Compositor>())
    if (CompositorRegistry::instance().find(n).needs_vulkan) out.push_back(n);
  return out;
}
INSTANTIATE_TEST_SUITE_P(Registry, EveryDeviceCompositor, testing::ValuesIn(device_compositors()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace strata
