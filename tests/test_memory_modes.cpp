// The memory modes (render.memory, core/vulkan/device_memory.hpp): staged memory, where no buffer a kernel
// uses is mapped and every copy goes through staging, gives the same bits as mapped memory for every
// device sorter and compositor, under the validation layer's synchronisation checks; and the run record
// says which mode ran and what crossed between host and device.
#include <gtest/gtest.h>

#include <cstring>

#include "core/config.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/vulkan/device_memory.hpp"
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
  unified.memoryTypes[0] = {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 0};
  EXPECT_EQ(choose_memory_mode(unified, "auto").mode, MemoryMode::mapped);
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

class EveryDeviceSorter : public testing_support::VulkanTest, public testing::WithParamInterface<std::string> {};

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
