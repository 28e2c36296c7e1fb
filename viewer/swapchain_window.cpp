#include "viewer/swapchain_window.hpp"

#include <algorithm>
#include <cstring>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>

#include <stb_image_write.h>

#include "core/error.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

namespace {

std::vector<std::string> window_extensions() {
  if (!glfwVulkanSupported()) throw Error("GLFW finds no Vulkan loader that can present to a window");
  uint32_t n = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&n);
  return std::vector<std::string>(names, names + n);
}

void barrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to, VkAccessFlags src, VkAccessFlags dst,
             VkPipelineStageFlags src_stage, VkPipelineStageFlags dst_stage) {
  VkImageMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
  b.srcAccessMask = src;
  b.dstAccessMask = dst;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

}  // namespace

SwapchainWindow::SwapchainWindow(int width, int height, const std::string& title, const std::string& device, bool validation) {
  if (!glfwInit()) throw Error("GLFW cannot start: no display? (set DISPLAY, or run under xvfb-run)");
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window_) {
    glfwTerminate();
    throw Error("GLFW cannot open a window");
  }
  VulkanContext::Options o{device, validation, window_extensions(), [this](VkInstance instance) {
                             VkSurfaceKHR surface = VK_NULL_HANDLE;
                             vk_check(glfwCreateWindowSurface(instance, window_, nullptr, &surface), "glfwCreateWindowSurface");
                             return surface;
                           }};
  ctx_ = std::make_unique<VulkanContext>(o);
  VkDevice d = ctx_->device();
  VkCommandPoolCreateInfo pi{};
  pi.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pi.queueFamilyIndex = ctx_->queue_family();
  vk_check(vkCreateCommandPool(d, &pi, nullptr, &pool_), "vkCreateCommandPool");
  VkCommandBufferAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  ai.commandPool = pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  vk_check(vkAllocateCommandBuffers(d, &ai, &cmd_), "vkAllocateCommandBuffers");
  VkSemaphoreCreateInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO;
  vk_check(vkCreateSemaphore(d, &si, nullptr, &acquired_), "vkCreateSemaphore");
  vk_check(vkCreateSemaphore(d, &si, nullptr, &rendered_), "vkCreateSemaphore");
  VkFenceCreateInfo fi{};
  fi.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  fi.flags = VK_FENCE_CREATE_SIGNALED_BIT;
  vk_check(vkCreateFence(d, &fi, nullptr, &in_flight_), "vkCreateFence");
  create_swapchain();
  init_imgui();
}

SwapchainWindow::~SwapchainWindow() {
  if (ctx_) {
    VkDevice d = ctx_->device();
    vkDeviceWaitIdle(d);
    if (imgui_ready_) {
      ImGui_ImplVulkan_Shutdown();
      ImGui_ImplGlfw_Shutdown();
      ImGui::DestroyContext();
    }
    if (imgui_pool_) vkDestroyDescriptorPool(d, imgui_pool_, nullptr);
    destroy_swapchain();
    if (render_pass_) vkDestroyRenderPass(d, render_pass_, nullptr);
    if (picture_) vkDestroyImage(d, picture_, nullptr);
    if (picture_memory_) vkFreeMemory(d, picture_memory_, nullptr);
    staging_ = Buffer();
    capture_ = Buffer();
    vkDestroyFence(d, in_flight_, nullptr);
    vkDestroySemaphore(d, acquired_, nullptr);
    vkDestroySemaphore(d, rendered_, nullptr);
    vkDestroyCommandPool(d, pool_, nullptr);
    ctx_.reset();
  }
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

bool SwapchainWindow::should_close() const { return glfwWindowShouldClose(window_); }

void SwapchainWindow::create_swapchain() {
  VkPhysicalDevice pd = ctx_->physical_device();
  VkSurfaceKHR surface = ctx_->surface();
  VkSurfaceCapabilitiesKHR caps;
  vk_check(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(pd, surface, &caps), "vkGetPhysicalDeviceSurfaceCapabilitiesKHR");
  uint32_t n = 0;
  vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface, &n, nullptr);
  std::vector<VkSurfaceFormatKHR> formats(n);
  vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface, &n, formats.data());
  // UNORM, not SRGB: the window shows the stored 8-bit values, as DESIGN.md's PNG does.
  VkSurfaceFormatKHR chosen{VK_FORMAT_UNDEFINED, VK_COLOR_SPACE_SRGB_NONLINEAR_KHR};
  for (const auto& f : formats)
    if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) chosen = f;
  if (chosen.format == VK_FORMAT_UNDEFINED) throw Error("the window surface offers no 8-bit UNORM format");
  format_ = chosen.format;
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  extent_ = caps.currentExtent.width != UINT32_MAX
                ? caps.currentExtent
                : VkExtent2D{std::clamp<uint32_t>(fw, caps.minImageExtent.width, caps.maxImageExtent.width),
                             std::clamp<uint32_t>(fh, caps.minImageExtent.height, caps.maxImageExtent.height)};
  VkSwapchainCreateInfoKHR ci{};
  ci.sType = VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR;
  ci.surface = surface;
  ci.minImageCount = std::max(2u, caps.minImageCount);
  if (caps.maxImageCount) ci.minImageCount = std::min(ci.minImageCount, caps.maxImageCount);
  ci.imageFormat = chosen.format;
  ci.imageColorSpace = chosen.colorSpace;
  ci.imageExtent = extent_;
  ci.imageArrayLayers = 1;
  ci.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  ci.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ci.preTransform = caps.currentTransform;
  ci.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  ci.presentMode = VK_PRESENT_MODE_FIFO_KHR;
  ci.clipped = VK_TRUE;
  VkDevice d = ctx_->device();
  vk_check(vkCreateSwapchainKHR(d, &ci, nullptr, &swapchain_), "vkCreateSwapchainKHR");
  vkGetSwapchainImagesKHR(d, swapchain_, &n, nullptr);
  images_.resize(n);
  vkGetSwapchainImagesKHR(d, swapchain_, &n, images_.data());

  if (!render_pass_) {
    VkAttachmentDescription a{};
    a.format = format_;
    a.samples = VK_SAMPLE_COUNT_1_BIT;
    a.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
    a.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    a.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    a.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    a.initialLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    a.finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
    VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkSubpassDescription sub{};
    sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    sub.colorAttachmentCount = 1;
    sub.pColorAttachments = &ref;
    VkRenderPassCreateInfo rp{};
    rp.sType = VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO;
    rp.attachmentCount = 1;
    rp.pAttachments = &a;
    rp.subpassCount = 1;
    rp.pSubpasses = &sub;
    vk_check(vkCreateRenderPass(d, &rp, nullptr, &render_pass_), "vkCreateRenderPass");
  }
  for (VkImage image : images_) {
    VkImageViewCreateInfo vi{};
    vi.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
    vi.image = image;
    vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vi.format = format_;
    vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VkImageView view;
    vk_check(vkCreateImageView(d, &vi, nullptr, &view), "vkCreateImageView");
    views_.push_back(view);
    VkFramebufferCreateInfo fb{};
    fb.sType = VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO;
    fb.renderPass = render_pass_;
    fb.attachmentCount = 1;
    fb.pAttachments = &view;
    fb.width = extent_.width;
    fb.height = extent_.height;
    fb.layers = 1;
    VkFramebuffer framebuffer;
    vk_check(vkCreateFramebuffer(d, &fb, nullptr, &framebuffer), "vkCreateFramebuffer");
    framebuffers_.push_back(framebuffer);
  }
}

void SwapchainWindow::destroy_swapchain() {
  VkDevice d = ctx_->device();
  for (auto f : framebuffers_) vkDestroyFramebuffer(d, f, nullptr);
  for (auto v : views_) vkDestroyImageView(d, v, nullptr);
  framebuffers_.clear();
  views_.clear();
  images_.clear();
  if (swapchain_) vkDestroySwapchainKHR(d, swapchain_, nullptr);
  swapchain_ = VK_NULL_HANDLE;
}

void SwapchainWindow::init_imgui() {
  VkDevice d = ctx_->device();
  VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16}};
  VkDescriptorPoolCreateInfo pi{};
  pi.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  pi.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
  pi.maxSets = 16;
  pi.poolSizeCount = 1;
  pi.pPoolSizes = sizes;
  vk_check(vkCreateDescriptorPool(d, &pi, nullptr, &imgui_pool_), "vkCreateDescriptorPool");
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForVulkan(window_, true);
  ImGui_ImplVulkan_InitInfo info{};
  info.Instance = ctx_->instance();
  info.PhysicalDevice = ctx_->physical_device();
  info.Device = d;
  info.QueueFamily = ctx_->queue_family();
  info.Queue = ctx_->queue();
  info.DescriptorPool = imgui_pool_;
  info.MinImageCount = 2;
  info.ImageCount = static_cast<uint32_t>(images_.size());
  info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  ImGui_ImplVulkan_Init(&info, render_pass_);
  ctx_->run([](VkCommandBuffer cmd) { ImGui_ImplVulkan_CreateFontsTexture(cmd); });
  ImGui_ImplVulkan_DestroyFontUploadObjects();
  imgui_ready_ = true;
}

void SwapchainWindow::upload_image(const std::vector<uint8_t>& rgba8, int w, int h) {
  VkDevice d = ctx_->device();
  ensure_capacity(*ctx_, staging_, rgba8.size(), "viewer picture staging buffer", BufferRole::staging);
  std::memcpy(staging_.data(), rgba8.data(), rgba8.size());
  if (w == picture_w_ && h == picture_h_ && picture_) return;
  if (picture_) vkDestroyImage(d, picture_, nullptr), picture_ = VK_NULL_HANDLE;
  if (picture_memory_) vkFreeMemory(d, picture_memory_, nullptr), picture_memory_ = VK_NULL_HANDLE;
  VkImageCreateInfo ii{};
  ii.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO;
  ii.imageType = VK_IMAGE_TYPE_2D;
  ii.format = VK_FORMAT_R8G8B8A8_UNORM;
  ii.extent = {static_cast<uint32_t>(w), static_cast<uint32_t>(h), 1};
  ii.mipLevels = 1;
  ii.arrayLayers = 1;
  ii.samples = VK_SAMPLE_COUNT_1_BIT;
  ii.tiling = VK_IMAGE_TILING_OPTIMAL;
  ii.usage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  ii.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  vk_check(vkCreateImage(d, &ii, nullptr, &picture_), "vkCreateImage");
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(d, picture_, &req);
  VkPhysicalDeviceMemoryProperties mp;
  vkGetPhysicalDeviceMemoryProperties(ctx_->physical_device(), &mp);
  uint32_t type = UINT32_MAX;
  for (uint32_t i = 0; i < mp.memoryTypeCount; ++i)
    if ((req.memoryTypeBits & (1u << i)) &&
        (type == UINT32_MAX || (mp.memoryTypes[i].propertyFlags & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)))
      type = i;
  VkMemoryAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = type;
  vk_check(vkAllocateMemory(d, &ai, nullptr, &picture_memory_), "vkAllocateMemory (viewer picture)");
  vk_check(vkBindImageMemory(d, picture_, picture_memory_, 0), "vkBindImageMemory");
  picture_w_ = w, picture_h_ = h;
}

void SwapchainWindow::present(const std::vector<uint8_t>& rgba8, int w, int h, Area area) {
  VkDevice d = ctx_->device();
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  if (fw == 0 || fh == 0) return;  // minimised
  vkWaitForFences(d, 1, &in_flight_, VK_TRUE, UINT64_MAX);
  const bool have = w > 0 && h > 0 && !rgba8.empty() && area.w > 0 && area.h > 0;
  if (have) upload_image(rgba8, w, h);
  uint32_t index = 0;
  VkResult r = vkAcquireNextImageKHR(d, swapchain_, UINT64_MAX, acquired_, VK_NULL_HANDLE, &index);
  if (r == VK_ERROR_OUT_OF_DATE_KHR || static_cast<uint32_t>(fw) != extent_.width || static_cast<uint32_t>(fh) != extent_.height) {
    vkDeviceWaitIdle(d);
    destroy_swapchain();
    create_swapchain();
    if (r == VK_SUCCESS || r == VK_SUBOPTIMAL_KHR) {
      // The acquired image belonged to the old swapchain: let its semaphore be signalled and waited on.
      std::lock_guard lock(ctx_->queue_mutex());
      VkPipelineStageFlags stage = VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT;
      VkSubmitInfo si{};
      si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
      si.waitSemaphoreCount = 1;
      si.pWaitSemaphores = &acquired_;
      si.pWaitDstStageMask = &stage;
      vkQueueSubmit(ctx_->queue(), 1, &si, VK_NULL_HANDLE);
      vkQueueWaitIdle(ctx_->queue());
    }
    return;
  }
  vk_check(r == VK_SUBOPTIMAL_KHR ? VK_SUCCESS : r, "vkAcquireNextImageKHR");
  vkResetFences(d, 1, &in_flight_);
  vkResetCommandBuffer(cmd_, 0);
  VkCommandBufferBeginInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkBeginCommandBuffer(cmd_, &bi);
  VkImage target = images_[index];
  barrier(cmd_, target, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0, VK_ACCESS_TRANSFER_WRITE_BIT,
          VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
  const VkClearColorValue grey{{0.12f, 0.12f, 0.13f, 1.0f}};
  const VkImageSubresourceRange all{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdClearColorImage(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &grey, 1, &all);
  if (have) {
    barrier(cmd_, picture_, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0, VK_ACCESS_TRANSFER_WRITE_BIT,
            VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
    VkBufferImageCopy copy{};
    copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    copy.imageExtent = {static_cast<uint32_t>(w), static_cast<uint32_t>(h), 1};
    vkCmdCopyBufferToImage(cmd_, staging_.handle(), picture_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &copy);
    barrier(cmd_, picture_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_ACCESS_TRANSFER_WRITE_BIT,
            VK_ACCESS_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
    // The area clipped to the swapchain image (the window may have changed size since it was laid out).
    const int ox = std::clamp(area.x, 0, int(extent_.width)), oy = std::clamp(area.y, 0, int(extent_.height));
    const int dw = std::min(area.w, int(extent_.width) - ox), dh = std::min(area.h, int(extent_.height) - oy);
    VkImageBlit blit{};
    blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.srcOffsets[1] = {w, h, 1};
    blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.dstOffsets[0] = {ox, oy, 0};
    blit.dstOffsets[1] = {ox + dw, oy + dh, 1};
    if (dw > 0 && dh > 0)
      vkCmdBlitImage(cmd_, picture_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit,
                     dw == w && dh == h ? VK_FILTER_NEAREST : VK_FILTER_LINEAR);
  }
  barrier(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ACCESS_TRANSFER_WRITE_BIT,
          VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
          VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT);
  VkRenderPassBeginInfo rb{};
  rb.sType = VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO;
  rb.renderPass = render_pass_;
  rb.framebuffer = framebuffers_[index];
  rb.renderArea = {{0, 0}, extent_};
  vkCmdBeginRenderPass(cmd_, &rb, VK_SUBPASS_CONTENTS_INLINE);
  ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cmd_);
  vkCmdEndRenderPass(cmd_);
  const bool capture = !capture_path_.empty();
  if (capture) {
    ensure_capacity(*ctx_, capture_, std::size_t{extent_.width} * extent_.height * 4, "window capture buffer", BufferRole::staging);
    barrier(cmd_, target, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
            VK_ACCESS_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
    VkBufferImageCopy copy{};
    copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    copy.imageExtent = {extent_.width, extent_.height, 1};
    vkCmdCopyImageToBuffer(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, capture_.handle(), 1, &copy);
    barrier(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, VK_ACCESS_TRANSFER_READ_BIT, 0,
            VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  }
  vkEndCommandBuffer(cmd_);
  VkPipelineStageFlags wait = VK_PIPELINE_STAGE_TRANSFER_BIT;
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.waitSemaphoreCount = 1;
  si.pWaitSemaphores = &acquired_;
  si.pWaitDstStageMask = &wait;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  si.signalSemaphoreCount = 1;
  si.pSignalSemaphores = &rendered_;
  std::lock_guard lock(ctx_->queue_mutex());
  vk_check(vkQueueSubmit(ctx_->queue(), 1, &si, in_flight_), "vkQueueSubmit (viewer)");
  VkPresentInfoKHR pi{};
  pi.sType = VK_STRUCTURE_TYPE_PRESENT_INFO_KHR;
  pi.waitSemaphoreCount = 1;
  pi.pWaitSemaphores = &rendered_;
  pi.swapchainCount = 1;
  pi.pSwapchains = &swapchain_;
  pi.pImageIndices = &index;
  r = vkQueuePresentKHR(ctx_->queue(), &pi);
  if (r != VK_SUCCESS && r != VK_SUBOPTIMAL_KHR && r != VK_ERROR_OUT_OF_DATE_KHR) vk_check(r, "vkQueuePresentKHR");
  if (capture) {
    vkWaitForFences(d, 1, &in_flight_, VK_TRUE, UINT64_MAX);
    std::vector<uint8_t> rgba(std::size_t{extent_.width} * extent_.height * 4);
    const uint8_t* px = capture_.as<uint8_t>();
    const bool bgra = format_ == VK_FORMAT_B8G8R8A8_UNORM;
    for (std::size_t i = 0; i < rgba.size(); i += 4) {
      rgba[i] = px[i + (bgra ? 2 : 0)], rgba[i + 1] = px[i + 1], rgba[i + 2] = px[i + (bgra ? 0 : 2)], rgba[i + 3] = 255;
    }
    stbi_write_png(capture_path_.c_str(), int(extent_.width), int(extent_.height), 4, rgba.data(), int(extent_.width) * 4);
    capture_path_.clear();
  }
}

}  // namespace strata
