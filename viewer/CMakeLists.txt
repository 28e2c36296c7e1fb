# strata-view, the interactive viewer: GLFW window, Vulkan swapchain, Dear ImGui panel (Debian's
# libimgui-dev is a static library with the GLFW and Vulkan backends).
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
find_package(glfw3 REQUIRED)
add_executable(strata-view main.cpp colour_maps.cpp comparison.cpp fast_methods.cpp frame_budget.cpp render_worker.cpp
               swapchain_window.cpp view_scene.cpp viewer_app.cpp viewer_panel.cpp)
target_link_libraries(strata-view PRIVATE strata_pipeline strata_modules PkgConfig::IMGUI PkgConfig::STB glfw CLI11::CLI11)
