// strata-view: the interactive viewer (one node).
#include <cstdio>

#include <CLI/CLI.hpp>

#include "viewer/viewer_app.hpp"

int main(int argc, char** argv) {
  CLI::App app{"strata-view: render a scene interactively through the strata pipeline"};
  strata::ViewerOptions o;
  std::string scene, size, screenshot, window_shot, timings, save_view;
  app.add_option("scene", scene, "scene file (TOML)")->required();
  app.add_option("--set", o.sets, "override a scene key, as for strata render")->type_name("KEY=VALUE");
  app.add_flag("--scene-methods", o.scene_methods, "start on the scene's own methods, not the fastest exact ones");
  app.add_option("--size", size, "window size, e.g. 800x640; default: the scene's image beside the panel")->type_name("WxH");
  app.add_option("--budget", o.budget_ms, "frame-time budget while the view moves, in milliseconds (default 66)");
  app.add_option("--compare", o.compare, "method set B: keys over A's, as --set takes them (render. may be left out)")
      ->type_name("KEY=VALUE");
  app.add_option("--view", o.view, "how B is shown: off, split, toggle, difference, a-reference, b-reference");
  app.add_option("--divider", o.divider, "split view: the divider's place across the image, 0..1 (default 0.5)");
  app.add_option("--colour-map", o.colour_map, "start with a colour map: Cool to Warm, Viridis, Inferno, Black-Body, Grayscale");
  app.add_option("--open", o.open, "scripted: open this mesh or scene file once the first view is refined (as a drop would)");
  app.add_flag("--interrupt-refinement", o.interrupt, "scripted: one more orbit step while the final refinement runs, which cancels it");
  app.add_option("--frames", o.frames, "scripted: at least this many frames of the scene's view, refined, then the outputs, then exit");
  app.add_option("--orbit", o.orbit, "scripted: this many moving frames orbiting, then rest until refined, then the outputs, then exit");
  app.add_option("--orbit-degrees", o.orbit_degrees, "scripted: degrees a frame (default 3, as a drag would)");
  app.add_option("--timings", timings, "scripted: the frames' times and the refinement's as JSON");
  app.add_option("--screenshot", screenshot, "scripted: the refined image of the scene's own view at its own size (PNG, and EXR beside it)");
  app.add_option("--window-screenshot", window_shot, "scripted: the window as shown, panel included (PNG)");
  app.add_option("--save-view", save_view, "scripted: the final view as a scene file, its image beside it (PNG, EXR)");
  app.add_option("--device", o.device, "Vulkan device: auto, an index, or part of its name");
  app.add_flag("--validation", o.validation, "the Vulkan validation layer; exit non-zero if it reports anything");
  CLI11_PARSE(app, argc, argv);
  try {
    o.scene_file = scene;
    o.screenshot = screenshot;
    o.window_shot = window_shot;
    o.timings = timings;
    o.save_view = save_view;
    if (!size.empty() && std::sscanf(size.c_str(), "%dx%d", &o.width, &o.height) != 2)
      throw std::runtime_error("--size " + size + ": expected WxH, e.g. 800x640");
    if (o.budget_ms <= 0) throw std::runtime_error("--budget must be positive");
    const bool scripted = o.frames > 0 || o.orbit > 0;
    if (!scripted && (!screenshot.empty() || !window_shot.empty() || !timings.empty() || !save_view.empty()))
      o.frames = 1;  // an output asked for makes the run scripted
    strata::ViewerApp viewer(o);
    return viewer.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata-view: error: %s\n", e.what());
    return 1;
  }
}
