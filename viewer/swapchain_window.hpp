#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/vulkan/vulkan_buffer.hpp"

struct GLFWwindow;

namespace strata {

class VulkanContext;

// The viewer's window: GLFW, a Vulkan surface and UNORM swapchain (so the window shows the values the
// PNG holds), one frame in flight. Each frame the last rendered image is scaled into the window and the
// Dear ImGui panel drawn over it. Owns every window-side Vulkan object; the context owns the surface.
class SwapchainWindow {
 public:
  // Creates the window and a Vulkan context able to present to it.
  SwapchainWindow(int width, int height, const std::string& title, const std::string& device, bool validation);
  ~SwapchainWindow();
  SwapchainWindow(const SwapchainWindow&) = delete;
  SwapchainWindow& operator=(const SwapchainWindow&) = delete;

  GLFWwindow* window() const { return window_; }
  VulkanContext& vulkan() const { return *ctx_; }
  bool should_close() const;

  // Shows `rgba8` (w×h, top row first, already composited over the background) scaled into `area` of the
  // window (framebuffer pixels), then the panel ImGui has rendered for this frame. Rebuilds the swapchain
  // when the window changed size.
  struct Area {
    int x = 0, y = 0, w = 0, h = 0;
  };
  void present(const std::vector<uint8_t>& rgba8, int w, int h, Area area);
  // Writes the next presented frame, panel and all, to a PNG (for documentation and scripted checks).
  void capture_next_frame(const std::string& path) { capture_path_ = path; }

 private:
  void create_swapchain();
  void destroy_swapchain();
  void init_imgui();
  void upload_image(const std::vector<uint8_t>& rgba8, int w, int h);

  GLFWwindow* window_ = nullptr;
  std::unique_ptr<VulkanContext> ctx_;
  VkSwapchainKHR swapchain_ = VK_NULL_HANDLE;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  VkExtent2D extent_{};
  std::vector<VkImage> images_;
  std::vector<VkImageView> views_;
  std::vector<VkFramebuffer> framebuffers_;
  VkRenderPass render_pass_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkSemaphore acquired_ = VK_NULL_HANDLE, rendered_ = VK_NULL_HANDLE;
  VkFence in_flight_ = VK_NULL_HANDLE;
  VkDescriptorPool imgui_pool_ = VK_NULL_HANDLE;
  // The rendered picture on the device, the source of the scaling blit.
  Buffer staging_;
  VkImage picture_ = VK_NULL_HANDLE;
  VkDeviceMemory picture_memory_ = VK_NULL_HANDLE;
  int picture_w_ = 0, picture_h_ = 0;
  bool imgui_ready_ = false;
  std::string capture_path_;
  Buffer capture_;
};

}  // namespace strata
