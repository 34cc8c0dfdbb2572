// `mcgim view`: a GLFW window with a Vulkan swapchain showing an MCGIM expanded on the GPU (§3) by
// the engine, with a Dear ImGui 1.86 overlay (statistics, chart table, 2D geometry-image view, render modes,
// builder options with Rebuild, screenshots). A mesh is built (§4) in a background thread with a progress bar.
// Scripted runs (frames > 0) render a fixed number of frames once the model is shown, then exit; they are how
// the tests drive the viewer under Xvfb.
#pragma once

#include <optional>
#include <string>

#include "build.h"
#include "camera.h"

namespace mcgim {

struct ViewerOptions {
  std::string file;                // MCGIM (.exr), mesh or scene (.json); empty: an empty window (drop a file on it)
  std::string grid;                // COLUMNSxROWS: `file` as a scene of that many instances
  bool cull = true;                // scenes: GPU culling of tiles outside the view or facing away (C toggles)
  bool occlusion = false;          // scenes: also cull tiles behind the depth of the frame before
  int width = 1280, height = 720;  // window size in screen coordinates
  std::string mode = "shaded";     // engine render mode: shaded | charts | normals | wireframe | seams
  bool vsync = true;               // FIFO; off: MAILBOX, else IMMEDIATE
  int msaa = 4;                    // multisample antialiasing: samples a pixel (1: off; the device's largest up to it)
  bool validation = false;         // Vulkan validation layers; every message counts in ViewerReport
  std::string device;              // Vulkan device name substring (else MCGIM_DEVICE, else the engine's ranking)
  BuildOptions build;              // for meshes, and the Rebuild button's starting values
  size_t psnr_samples = 200000;    // area-uniform samples of the overlay's PSNR (figures to report use 1M)
  bool draw_source = false;        // draw the source mesh as an ordinary indexed mesh instead of the MCGIM
  std::string texture;             // the MCGIM's k× texture (`mcgim texture`): enables and starts the texture mode
  int level = -1;                  // a chain's level to draw; -1: the coarsest whose error projects to <= 1 pixel
  bool normal_map = false;         // start shading with the normal maps beside the MCGIM (a scripted run fails without)
  // Scripted run.
  int frames = 0;                           // > 0: exit after this many frames with the model shown
  std::string screenshot;                   // PNG of the last frame (window with overlay), written before exiting
  double orbit_deg = 0;                     // yaw turned over the scripted frames, in equal steps
  std::optional<UpAxis> up;                 // the model's up axis (none: the one the MCGIM records, else +Y); U cycles
  long select_chart = -1;                   // chart selected from the first scripted frame
  int pick_x = -1, pick_y = -1;             // framebuffer pixel clicked in the last scripted frame (picks a chart)
  int resize_width = 0, resize_height = 0;  // window resized to this at a third of the scripted frames
  std::string drop_file;                    // dropped on the window (through the GLFW drop callback) halfway; the run
                                            // then goes on until that file is shown (or fails to load)
  double load_timeout_s = 600;              // scripted: give up when the model is not shown after this long
};

struct ViewerReport {
  int frames = 0;  // frames presented with the model shown
  std::string up;  // the up axis the last model was shown with ("+y", ...)
  size_t validation_messages = 0;
  double mean_frame_ms = 0, median_frame_ms = 0;      // CPU frame-to-frame time over frames with the model
  long selected_chart = -1;                           // at exit
  long picked_chart = -1;                             // result of the scripted pick (-1: background or none)
  int framebuffer_width = 0, framebuffer_height = 0;  // at exit
  int msaa_samples = 1;                               // samples a pixel of the window's framebuffer
  size_t triangles = 0;                               // drawn per frame (at exit)
  size_t drawn_level = 0;                             // the level of detail drawn in the last frame
  size_t levels = 0;                                  // levels of the model shown (1 for a single image)
  bool drew_source = false;                           // the source mesh was drawn instead of the MCGIM (at exit)
  bool drew_texture = false;                          // the MCGIM was drawn textured (at exit)
  bool drew_normal_map = false;                       // the MCGIM was shaded with its normal maps (at exit)
  std::string shown_file;                             // the file whose model is shown at exit
  int models_shown = 0;                               // models loaded and shown during the run
  // Scenes: the last frame's figures (engine/gpu_scene.h SceneStats), and whether it was culled.
  size_t scene_instances = 0, scene_tiles = 0, scene_tiles_drawn = 0, scene_draws = 0;
  bool culled = false, occlusion = false;
  std::string device;
};

// Opens the window and runs until it is closed (or the scripted frames are done). ErrorCode::Io when the
// window cannot be made (no display), ErrorCode::Vulkan for device/swapchain set-up, the loader's or the
// builder's Error for a bad first file (files dropped later report in the window instead).
Result<ViewerReport> runViewer(const ViewerOptions& options);

}  // namespace mcgim
