#include "core/distributed/distributed_pipeline.hpp"

#include <algorithm>
#include <cfloat>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>

#include <mpi.h>
#include <nlohmann/json.hpp>

#include "core/distributed/mesh_partition.hpp"
#include "core/distributed/mpi_session.hpp"
#include "core/distributed/tile_exchange.hpp"
#include "core/error.hpp"
#include "core/memory.hpp"
#include "core/pipeline/image_stage.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/pipeline/run_record.hpp"
#include "core/projector.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

namespace {

using json = nlohmann::json;

// The steps a rank spends on a frame (DESIGN.md "Run record", `ranks`). `pack`: handing the lists to the
// exchange (no copy); `exchange`: what the rank's own threads waited on it (a projection rank for frame f's
// sends to finish before it reuses their buffers, a compositor for frame f to arrive); `build`: the
// compositor's lists from the received shares (offsets, and the host's gathers; a device sorter's
// gather is part of `upload`, a fused CPU compositor's of `composite`); `transfer`: frame f on the exchange thread, from posting its first message
// to completing its last, which overlaps the other steps: 1 − exchange / transfer is the overlap got.
enum Step { Project, Pack, Exchange, Build, Upload, Sort, Composite, Assemble, Write, Transfer, kSteps };
constexpr const char* kStepNames[kSteps] = {"project", "pack",     "exchange", "build", "upload",
                                            "sort",    "composite", "assemble", "write", "transfer"};

// Per rank, per frame: wall seconds of each step and when it ended (seconds since the common start; upload,
// sort and composite alternate batch by batch, so each ends when the image stage does). Plain doubles
// (value-initialised to zero), so that frames travel to compositor 0 as a double array.
struct FrameTimes {
  double seconds[kSteps], end[kSteps];
  void set(Step s, double secs, double at) { seconds[s] = secs, end[s] = at; }
};
constexpr int kTimeFields = sizeof(FrameTimes) / sizeof(double);

// Per frame, what compositor 0 sums (maximum for the longest list) over compositors for the run record.
struct FrameCounts {
  unsigned long long segments, covered_pixels, longest_list, inversions;
};
constexpr int kCountFields = sizeof(FrameCounts) / sizeof(unsigned long long);

[[noreturn]] void abort_run(int rank, const char* role, const std::string& message) {
  std::fprintf(stderr, "strata: error: rank %d (%s): %s\n", rank, role, message.c_str());
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();
}

// Which part this rank plays: ranks 0..N−1 project, N..N+P−1 composite; one process plays both.
struct Roles {
  int n = 1, p = 1, world = 1, rank = 0;
  bool projector = false, compositor = false;
  int projector_index = -1, compositor_index = -1;

  bool alone() const { return world == 1; }
  int compositor_rank(int c) const { return alone() ? 0 : n + c; }
  const char* name() const { return projector && compositor ? "projector and compositor" : projector ? "projector" : "compositor"; }
  static const char* name_of(int r, int n, int world) {
    const bool proj = world == 1 || r < n, comp = world == 1 || r >= n;
    return proj && comp ? "both" : proj ? "projector" : "compositor";
  }
};

// A startup stage every rank reaches together: false (after the lowest failing rank has printed its
// error, once) when any rank failed.
bool all_succeeded(const Roles& roles, const std::string& error) {
  int failing = 0;
  const std::string first = first_error(!error.empty(), error, &failing);
  if (first.empty()) return true;
  if (roles.rank == failing) std::fprintf(stderr, "strata: error: rank %d (%s): %s\n", failing, roles.name(), first.c_str());
  return false;
}

// Quantities over the whole mesh, never one part: bounds (the fitted camera), scalar range (the default
// transfer function), the longest edge and the cell count.
MeshStats global_stats(const Mesh& part, bool holds_part) {
  const MeshStats local = compute_stats(part, false);
  const bool has = holds_part && !part.tets.empty();
  double lo[4] = {has ? local.bounds_min.x : DBL_MAX, has ? local.bounds_min.y : DBL_MAX, has ? local.bounds_min.z : DBL_MAX,
                  has ? double(local.scalar_min) : DBL_MAX};
  double hi[5] = {has ? local.bounds_max.x : -DBL_MAX, has ? local.bounds_max.y : -DBL_MAX, has ? local.bounds_max.z : -DBL_MAX,
                  has ? double(local.scalar_max) : -DBL_MAX, local.max_edge};
  double glo[4], ghi[5];
  MPI_Allreduce(lo, glo, 4, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(hi, ghi, 5, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  unsigned long long cells = holds_part ? part.tets.size() : 0, total_cells = 0;
  MPI_Allreduce(&cells, &total_cells, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  MeshStats global;
  global.bounds_min = {glo[0], glo[1], glo[2]};
  global.bounds_max = {ghi[0], ghi[1], ghi[2]};
  global.scalar_min = static_cast<float>(glo[3]);
  global.scalar_max = static_cast<float>(ghi[3]);
  global.max_edge = ghi[4];
  global.tetrahedra = total_cells;
  return global;
}

// A JSON value from rank `from` to rank `to` (the projector's record and the mesh's description travel
// from projection rank 0 to compositor 0 this way).
json send_json(const json& value, int from, int to, int rank) {
  if (from == to) return value;
  if (rank == from) {
    const std::string s = value.dump();
    MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, to, 0, MPI_COMM_WORLD);
  } else if (rank == to) {
    MPI_Status status;
    MPI_Probe(from, 0, MPI_COMM_WORLD, &status);
    int length = 0;
    MPI_Get_count(&status, MPI_CHAR, &length);
    std::string s(static_cast<std::size_t>(length), '\0');
    MPI_Recv(s.data(), length, MPI_CHAR, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return json::parse(s);
  }
  return nullptr;
}

// Every rank together: this rank's Vulkan device (VulkanContext::Options::device) when `needs` says it
// opens one. render.device wins where the scene names one; else, with parallel.device = "local_rank" (the
// default), the rank's index among the ranks of its node that need a device, dealt round-robin over the
// node's devices of the kind "auto" would pick, with a warning from the node's first such rank where they
// must share.
std::string pick_device(const Scene& scene, bool needs, int rank) {
  MPI_Comm node = MPI_COMM_NULL, users = MPI_COMM_NULL;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank, MPI_INFO_NULL, &node);
  MPI_Comm_split(node, needs ? 0 : MPI_UNDEFINED, rank, &users);
  MPI_Comm_free(&node);
  if (users == MPI_COMM_NULL) return scene.device;
  int index = 0, count = 1;
  MPI_Comm_rank(users, &index);
  MPI_Comm_size(users, &count);
  MPI_Comm_free(&users);
  if (scene.device != "auto" || scene.parallel.device != "local_rank") return scene.device;
  const std::vector<std::size_t> devices = VulkanContext::preferred_devices();
  if (devices.empty()) return scene.device;  // the context says there is none, and what there is
  if (count > static_cast<int>(devices.size()) && index == 0) {
    char host[MPI_MAX_PROCESSOR_NAME] = {};
    int length = 0;
    MPI_Get_processor_name(host, &length);
    std::fprintf(stderr, "strata: warning: %d ranks on node %s need a Vulkan device and it has %zu; they share them round-robin\n",
                 count, host, devices.size());
  }
  return std::to_string(devices[static_cast<std::size_t>(index) % devices.size()]);
}

// One run of the N + P pipeline on one rank, step by step.
class DistributedRun {
 public:
  DistributedRun(const Scene& scene, const std::filesystem::path& prefix, const Roles& roles)
      : scene_(scene), cfg_(scene.parallel), prefix_(prefix), roles_(roles) {}

  int run() {
    if (!load() || !set_up()) return 1;
    MPI_Comm_split(MPI_COMM_WORLD, roles_.compositor ? 0 : MPI_UNDEFINED, roles_.rank, &comp_comm_);
    const int frames = scene_.warmup + cfg_.frames;
    if (!roles_.alone()) {
      TileExchange::Options o;
      o.projectors = roles_.n, o.compositors = roles_.p, o.rank = roles_.rank, o.frames = frames;
      o.part_segments = cfg_.part_segments;
      o.gather_threads = gather_threads();
      o.die_mid_exchange = cfg_.fail_rank == roles_.rank && cfg_.fail_stage == "exchange";
      exchange_ = std::make_unique<TileExchange>(
          layout_, o, [this] { return now(); }, [this](const std::string& message) { abort_run(roles_.rank, roles_.name(), message); });
    }
    times_.assign(static_cast<std::size_t>(frames), FrameTimes{});
    counts_.assign(static_cast<std::size_t>(frames), FrameCounts{});
    MPI_Barrier(MPI_COMM_WORLD);
    t0_ = MPI_Wtime();
    for (int f = 0; f < frames; ++f) frame(f);
    write_record();
    exchange_.reset();
    if (comp_comm_ != MPI_COMM_NULL) MPI_Comm_free(&comp_comm_);
    return 0;
  }

 private:
  double now() const { return MPI_Wtime() - t0_; }
  // The compositor's gathers run on as many threads as the most its modules take (`threads`, 0: all cores),
  // else one: a gather is a copy, as fast as the memory.
  int gather_threads() const {
    if (!stage_) return 1;
    int most = 1;
    for (const ModuleParams* p : {&stage_->compositor().params, &stage_->sorter().params})
      for (const auto& [name, value] : p->values())
        if (name == "threads") {
          const int t = static_cast<int>(std::get<int64_t>(value));
          if (t == 0) return 0;
          most = std::max(most, t);
        }
    return most;
  }
  void injected(const char* stage) const {
    if (cfg_.fail_rank == roles_.rank && cfg_.fail_stage == stage)
      throw Error(std::string("injected failure at stage '") + stage + "' (parallel.fail_rank)");
  }

  // Each projection rank its part of the mesh.
  bool load() {
    std::string error;
    try {
      injected("load");
      if (roles_.projector)
        part_ = load_mesh_part(scene_.mesh, parse_partition(cfg_.partition), roles_.projector_index, roles_.n, scene_.seed,
                               &mesh_info_);
    } catch (const std::exception& e) {
      error = e.what();
    }
    return all_succeeded(roles_, error);
  }

  // The camera, transfer function and tiles from the whole mesh; the modules of each role.
  bool set_up() {
    global_ = global_stats(part_, roles_.projector);
    std::string error;
    try {
      if (global_.tetrahedra == 0) throw Error("the mesh has no cells");
      camera_ = make_camera(scene_.camera, scene_.width, scene_.height, global_);
      tf_ = std::make_unique<TransferFunction>(scene_transfer_function(scene_, global_));
      layout_ = TileLayout(scene_.width, scene_.height, scene_.tiles_x, scene_.tiles_y, roles_.p, scene_.seed);
    } catch (const std::exception& e) {
      error = e.what();
    }
    if (!all_succeeded(roles_, error)) return false;
    const bool projector_vulkan = roles_.projector && ProjectorRegistry::instance().find(scene_.projector.name).needs_vulkan;
    const bool needs_vulkan = projector_vulkan || (roles_.compositor && scene_needs_vulkan(scene_));
    const std::string device = roles_.alone() ? scene_.device : pick_device(scene_, needs_vulkan, roles_.rank);
    try {
      if (needs_vulkan) {
        VulkanContext::Options o = vulkan_options(scene_);
        o.device = device;
        vulkan_ = std::make_unique<VulkanContext>(o);
      }
      if (roles_.projector)
        projector_ = create_module<Projector>(scene_.projector.name, scene_.projector.params, scene_.projector.where,
                                              projector_vulkan ? vulkan_.get() : nullptr);
      if (roles_.compositor) stage_ = std::make_unique<ImageStage>(scene_, vulkan_.get());
    } catch (const std::exception& e) {
      error = e.what();
    }
    return all_succeeded(roles_, error);
  }

  // Frame f. A projection rank projects it, takes back the buffers of frame f − 1 once they have gone (the
  // exchange thread sent them while this frame was projected) and hands this frame's lists over. A
  // compositor waits for frame f's shares (received while it composited frame f − 1), composites them as
  // they lie and assembles. One process composites its own lists.
  void frame(int f) {
    FrameTimes& ft = times_[f];
    const int view = std::max(0, f - scene_.warmup);
    if (roles_.alone() && stage_->whole_frame_on_device(*projector_.impl)) return device_frame(f, view);
    std::optional<SegmentLists> own;
    if (roles_.projector) {
      try {
        double s = now();
        injected("project");
        SegmentLists lists = projector_->project(part_, orbit(camera_, view * cfg_.orbit), layout_);
        ft.set(Project, now() - s, now());
        if (roles_.alone()) {
          own = std::move(lists);
        } else {
          if (f > 0) take_back(f - 1);
          s = now();
          exchange_->send(f, std::move(lists));
          ft.set(Pack, now() - s, now());
          if (f + 1 == static_cast<int>(times_.size())) take_back(f);
        }
      } catch (const std::exception& e) {
        abort_run(roles_.rank, roles_.name(), e.what());
      }
    }
    if (!roles_.compositor) return;

    try {
      injected("composite");
      double s = now();
      const ListGather* gather = nullptr;
      if (!own) {
        exchange_->wait_received(f);
        ft.set(Exchange, now() - s, now());
        ft.set(Transfer, exchange_->transfer_seconds(f), exchange_->transfer_end(f));
        s = now();
        gather = &exchange_->shares(f, received_);
      }
      const double offsets_seconds = now() - s;
      SegmentLists& lists = own ? *own : received_;
      PhaseTimes ph;
      std::size_t batches = 0;
      work_ = PhaseWork{};
      std::vector<glm::vec4> rgba = stage_->run(lists, *tf_, ph, batches, &work_, gather);
      const double stage_end = now();
      if (!own) exchange_->release(f);
      ft.set(Build, offsets_seconds + ph.build, stage_end);
      ft.set(Upload, ph.upload, stage_end), ft.set(Sort, ph.sort, stage_end), ft.set(Composite, ph.composite, stage_end);
      const ListStats ls = list_stats(lists);
      counts_[f] = {ls.segments, ls.covered_pixels, ls.longest_list, count_inversions(lists)};
      batches_ = batches;
      if (own) projector_->recycle(std::move(lists));
      assemble(f, view, rgba);
      stage_->recycle(std::move(rgba));
    } catch (const std::exception& e) {
      abort_run(roles_.rank, roles_.name(), e.what());
    }
  }

  // One process whose projector, sorter and compositor all work on the device: the whole frame stays there
  // (ImageStage::render_on_device), as in a single frame's run; only its colours come back.
  void device_frame(int f, int view) {
    FrameTimes& ft = times_[f];
    try {
      injected("project");
      injected("composite");
      PhaseTimes ph;
      std::size_t batches = 0;
      DeviceFrameStats frame;
      work_ = PhaseWork{};
      std::vector<glm::vec4> rgba = stage_->render_on_device(*projector_->on_device(), part_, orbit(camera_, view * cfg_.orbit), layout_,
                                                             device_lists_, *tf_, ph, batches, work_, frame);
      const double end = now();
      ft.set(Project, ph.project, end), ft.set(Sort, ph.sort, end), ft.set(Composite, ph.composite, end);
      counts_[f] = {frame.stats.segments, frame.stats.covered_pixels, frame.stats.longest_list, frame.inversions};
      batches_ = batches;
      whole_device_ = true;
      assemble(f, view, rgba);
      stage_->recycle(std::move(rgba));
    } catch (const std::exception& e) {
      abort_run(roles_.rank, roles_.name(), e.what());
    }
  }

  // A projection rank: frame f's buffers back from the exchange once sent, for the projector to reuse.
  void take_back(int f) {
    const double s = now();
    SegmentLists lists = exchange_->sent(f);
    times_[f].set(Exchange, now() - s, now());
    times_[f].set(Transfer, exchange_->transfer_seconds(f), exchange_->transfer_end(f));
    projector_->recycle(std::move(lists));
  }

  // Every compositor's tiles to compositor 0, which writes the image of each timed frame. A compositor's
  // tiles are one range of the list order, so each sends its range as it lies and compositor 0 receives
  // every range in its place.
  void assemble(int f, int view, const std::vector<glm::vec4>& rgba) {
    FrameTimes& ft = times_[f];
    const double s = now();
    const int c = roles_.compositor_index;
    std::vector<int> sizes(roles_.p), displs(roles_.p);
    for (int k = 0; k < roles_.p; ++k) {
      sizes[k] = static_cast<int>((layout_.group_end(k) - layout_.group_begin(k)) * 4);
      displs[k] = static_cast<int>(layout_.group_begin(k) * 4);
    }
    // Compositor 0's gathered colours, their memory kept from frame to frame (fresh pages cost as much as
    // the copy on a virtual machine).
    std::vector<glm::vec4>& ordered = gathered_;
    if (c == 0) size_buffer(ordered, layout_.pixel_count(), "the gathered colours of " + frame_name(layout_.width(), layout_.height()));
    MPI_Gatherv(rgba.data() + layout_.group_begin(c), sizes[c], MPI_FLOAT, ordered.data(), sizes.data(), displs.data(), MPI_FLOAT, 0,
                comp_comm_);
    if (c != 0) {
      ft.set(Assemble, now() - s, now());
      return;
    }
    ft.set(Assemble, now() - s, now());
    if (f < scene_.warmup) return;
    const double w = now();
    Image& image = image_;
    assemble_image(layout_, ordered, image);
    const std::string name = cfg_.frames == 1 ? prefix_.string() : prefix_.string() + "_" + std::to_string(view);
    if (prefix_.has_parent_path()) std::filesystem::create_directories(prefix_.parent_path());
    write_exr(name + ".exr", image);
    write_png(name + ".png", image, scene_.background);
    ft.set(Write, now() - w, now());
  }

  // Timings and counts of every rank, the projector's record and the mesh's description to compositor 0,
  // which writes the run record.
  void write_record() {
    const int root = roles_.compositor_rank(0);
    const std::size_t frames = times_.size();
    std::vector<double> mine(frames * kTimeFields);
    std::memcpy(mine.data(), times_.data(), mine.size() * sizeof(double));
    std::vector<double> every(roles_.rank == root ? mine.size() * roles_.world : 0);
    MPI_Gather(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, every.data(), static_cast<int>(mine.size()), MPI_DOUBLE, root,
               MPI_COMM_WORLD);
    std::vector<FrameCounts> sum(frames), max(frames);
    MPI_Reduce(counts_.data(), sum.data(), static_cast<int>(frames * kCountFields), MPI_UNSIGNED_LONG_LONG, MPI_SUM, root,
               MPI_COMM_WORLD);
    MPI_Reduce(counts_.data(), max.data(), static_cast<int>(frames * kCountFields), MPI_UNSIGNED_LONG_LONG, MPI_MAX, root,
               MPI_COMM_WORLD);
    // Each rank's Vulkan device, by name (empty: none).
    constexpr int kName = 256;
    char device[kName] = {};
    if (vulkan_) std::snprintf(device, kName, "%s", vulkan_->describe()["name"].get<std::string>().c_str());
    std::vector<char> devices(roles_.rank == root ? static_cast<std::size_t>(kName) * roles_.world : 0);
    MPI_Gather(device, kName, MPI_CHAR, devices.data(), kName, MPI_CHAR, root, MPI_COMM_WORLD);
    json projector_side;
    if (roles_.rank == 0)
      projector_side = {{"params", projector_.params.to_json()}, {"report", projector_->report()},
                        {"format", mesh_info_.format}, {"notes", mesh_info_.notes}, {"scalar", part_.scalar_name}};
    projector_side = send_json(projector_side, 0, root, roles_.rank);
    if (roles_.rank != root) return;

    auto times_of = [&](int r, std::size_t f) {
      FrameTimes t{};
      std::memcpy(&t, every.data() + (static_cast<std::size_t>(r) * frames + f) * kTimeFields, sizeof t);
      return t;
    };
    // Every step of every rank, each with the time it ended: a frame of an overlapped pipeline lasts from
    // one completion to the next, which no sum of these says.
    json ranks = json::array();
    for (int r = 0; r < roles_.world; ++r) {
      json fr = json::array();
      for (std::size_t f = 0; f < frames; ++f) {
        const FrameTimes t = times_of(r, f);
        json steps = {{"frame", static_cast<int>(f) - scene_.warmup}};
        for (int k = 0; k < kSteps; ++k) {
          steps[kStepNames[k]] = t.seconds[k];
          steps[std::string(kStepNames[k]) + "_end"] = t.end[k];
        }
        fr.push_back(steps);
      }
      const char* name = devices.data() + static_cast<std::size_t>(r) * kName;
      ranks.push_back({{"rank", r}, {"role", Roles::name_of(r, roles_.n, roles_.world)},
                       {"device", *name ? json(std::string(name)) : json(nullptr)}, {"frames", fr}});
    }
    // The DESIGN.md phases of the last frame: the slowest rank of each role.
    const std::size_t last = frames - 1;
    RunDescription run;
    for (int r = 0; r < roles_.world; ++r) {
      const FrameTimes t = times_of(r, last);
      run.phases.project = std::max(run.phases.project, t.seconds[Project]);
      run.phases.upload = std::max(run.phases.upload, t.seconds[Upload]);
      run.phases.sort = std::max(run.phases.sort, t.seconds[Sort]);
      run.phases.composite = std::max(run.phases.composite, t.seconds[Composite]);
      if (r == root) run.phases.assemble = t.seconds[Assemble] + t.seconds[Write];
    }
    run.scene = &scene_;
    run.projector = {scene_.projector.name, projector_side["params"], projector_side["report"]};
    run.sorter = module_record(stage_->sorter());
    run.compositor = module_record(stage_->compositor());
    run.sorter_bypassed = stage_->compositor()->sorts_lists();
    run.sorter_exact = stage_->sorter()->exact();
    run.stats = {global_.tetrahedra, sum[last].segments, sum[last].covered_pixels, max[last].longest_list, sum[last].inversions};
    run.warmup_seconds = scene_.warmup > 0 ? times_[scene_.warmup - 1].end[Assemble] : 0.0;
    run.batches = batches_;
    run.mesh_info.format = projector_side["format"].get<std::string>();
    run.mesh_info.notes = projector_side["notes"].get<std::vector<std::string>>();
    run.scalar_name = projector_side["scalar"].get<std::string>();
    run.camera = camera_;
    run.transfer_function = tf_.get();
    run.tiles_x = layout_.tiles_x(), run.tiles_y = layout_.tiles_y();
    run.vulkan_device = vulkan_ ? vulkan_->describe() : json(nullptr);
    // Compositor 0's device work in the last frame (the other compositors' is not gathered).
    if (vulkan_) run.work = work_record(*vulkan_, work_), run.work["rank"] = root;
    if (vulkan_ && whole_device_) run.work["lists"] = "on the device: projected, sorted and composited there, batch by batch";
    json rec = run_record(run);
    // The frame time of a sequence: the median wall time between successive timed frames' completion (their
    // image written) at this rank.
    if (cfg_.frames >= 2) {
      std::vector<double> gaps;
      for (std::size_t f = scene_.warmup + 1; f < frames; ++f) gaps.push_back(times_[f].end[Write] - times_[f - 1].end[Write]);
      std::sort(gaps.begin(), gaps.end());
      const std::size_t m = gaps.size() / 2;
      rec["period"] = gaps.size() % 2 ? gaps[m] : 0.5 * (gaps[m - 1] + gaps[m]);
    }
    rec["ranks"] = ranks;
    json per_frame = json::array();
    for (std::size_t f = scene_.warmup; f < frames; ++f)
      per_frame.push_back({{"frame", static_cast<int>(f) - scene_.warmup}, {"segments", sum[f].segments},
                           {"longest_list", max[f].longest_list}});
    rec["parallel"] = {{"projectors", roles_.n}, {"compositors", roles_.p}, {"world", roles_.world}, {"partition", cfg_.partition},
                       {"frames", cfg_.frames}, {"orbit", cfg_.orbit}, {"frame_stats", per_frame},
                       {"tets_per_s", rec.contains("period") ? json(global_.tetrahedra / rec["period"].get<double>()) : json(nullptr)}};
    std::ofstream(prefix_.string() + ".json") << rec.dump(2) << "\n";
    std::printf("%d projectors, %d compositors, %d frame(s): last frame project %.4f s, sort %.4f s, composite %.4f s, "
                "assemble %.4f s; %llu segments",
                roles_.n, roles_.p, cfg_.frames, run.phases.project, run.phases.sort, run.phases.composite, run.phases.assemble,
                sum[last].segments);
    if (rec.contains("period")) std::printf("; period %.4f s", rec["period"].get<double>());
    std::printf("\n");
  }

  const Scene& scene_;
  const ParallelConfig& cfg_;
  std::filesystem::path prefix_;
  Roles roles_;
  Mesh part_;
  SegmentLists device_lists_;  // a whole-device frame's offsets (one process), their memory kept for the next
  bool whole_device_ = false;
  MeshFileInfo mesh_info_;
  MeshStats global_;
  Camera camera_;
  std::unique_ptr<TransferFunction> tf_;
  TileLayout layout_;
  // The context first, so that it outlives every module holding its buffers (a device projector's too).
  std::unique_ptr<VulkanContext> vulkan_;
  ModuleInstance<Projector> projector_;
  std::unique_ptr<ImageStage> stage_;
  std::vector<glm::vec4> gathered_;
  Image image_;
  std::unique_ptr<TileExchange> exchange_;
  SegmentLists received_;  // a compositor's lists, kept from frame to frame
  MPI_Comm comp_comm_ = MPI_COMM_NULL;
  std::vector<FrameTimes> times_;
  std::vector<FrameCounts> counts_;
  std::size_t batches_ = 0;
  PhaseWork work_;
  double t0_ = 0.0;
};

}  // namespace

int run_distributed(const Scene& scene, const std::filesystem::path& prefix, MpiSession& mpi) {
  const ParallelConfig& cfg = scene.parallel;
  Roles roles;
  roles.n = cfg.projectors, roles.p = cfg.compositors, roles.world = mpi.size(), roles.rank = mpi.rank();
  if (roles.world > 1 && !mpi.threads_concurrent()) {
    if (mpi.rank() == 0)
      std::fprintf(stderr, "strata: error: this MPI does not let threads call it at once (MPI_THREAD_MULTIPLE), which the tile "
                           "exchange's thread needs\n");
    return 1;
  }
  if (!(roles.n + roles.p == roles.world || (roles.world == 1 && roles.n == 1 && roles.p == 1))) {
    if (mpi.rank() == 0)
      std::fprintf(stderr,
                   "strata: error: %d projectors + %d compositors need %d MPI ranks, and this run has %d "
                   "(mpirun -np %d, or one process for 1 + 1)\n",
                   roles.n, roles.p, roles.n + roles.p, roles.world, roles.n + roles.p);
    return 1;
  }
  roles.projector = roles.alone() || roles.rank < roles.n;
  roles.compositor = roles.alone() || roles.rank >= roles.n;
  roles.projector_index = roles.projector ? (roles.alone() ? 0 : roles.rank) : -1;
  roles.compositor_index = roles.compositor ? (roles.alone() ? 0 : roles.rank - roles.n) : -1;
  return DistributedRun(scene, prefix, roles).run();
}

}  // namespace strata
