// lift-world: render frames, record scripted episodes, print scene
// descriptions and benchmark the embedded world. See docs/world.md.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lift/common/image_io.h"
#include "lift/common/logging.h"
#include "lift/common/version.h"
#include "lift/world/scripted_agent.h"
#include "lift/world/world.h"

namespace {

using namespace lift::world;  // NOLINT: tool-local

constexpr int kExitUsage = 2;

// "64x64" -> height 64, width 64 (H x W).
void ParseSize(const std::string& s, int* h, int* w) {
  const size_t x = s.find('x');
  try {
    if (x == std::string::npos) throw std::invalid_argument("no x");
    size_t used = 0;
    *h = std::stoi(s.substr(0, x), &used);
    if (used != x) throw std::invalid_argument("bad height");
    *w = std::stoi(s.substr(x + 1), &used);
    if (used != s.size() - x - 1) throw std::invalid_argument("bad width");
  } catch (const std::exception&) {
    throw std::invalid_argument("bad --size '" + s + "'; want HxW, e.g. 64x64 or 160x256");
  }
}

// Nearest-neighbour upscale for viewing small frames.
std::vector<uint8_t> Upscale(const std::vector<uint8_t>& rgb, int h, int w, int k) {
  if (k <= 1) return rgb;
  std::vector<uint8_t> out(static_cast<size_t>(h) * k * w * k * 3);
  for (int y = 0; y < h * k; ++y) {
    for (int x = 0; x < w * k; ++x) {
      const uint8_t* p = &rgb[(static_cast<size_t>(y / k) * w + x / k) * 3];
      uint8_t* q = &out[(static_cast<size_t>(y) * w * k + x) * 3];
      q[0] = p[0];
      q[1] = p[1];
      q[2] = p[2];
    }
  }
  return out;
}

WorldOptions MakeOptions(const std::string& size, int max_steps) {
  WorldOptions o;
  ParseSize(size, &o.height, &o.width);
  o.max_steps = max_steps;
  const lift::Status st = o.Validate();
  if (!st.ok()) throw std::invalid_argument(st.message());
  return o;
}

int CmdRender(const std::string& setup_name, uint32_t seed, uint64_t episode_seed, const std::string& size,
              const std::string& policy, int steps, int scale, const std::string& out) {
  const Setup setup = ParseSetup(setup_name);
  const ScriptedPolicy scripted = ParseScriptedPolicy(policy);
  WorldOptions o = MakeOptions(size, std::max(steps + 1, 200));
  World world(o);
  world.Reset(setup, seed, episode_seed);
  ScriptedAgent agent(scripted.kind, setup, episode_seed, scripted.style);
  for (int i = 0; i < steps && !world.done(); ++i) {
    auto r = world.Step(agent.Act(world));
    if (!r.ok()) throw std::runtime_error(r.status().ToString());
  }
  if (scale < 1 || scale > 16) throw std::invalid_argument("--scale must be in [1, 16]");
  lift::image::WritePng(out, Upscale(world.RenderFrame(), world.height(), world.width(), scale), world.height() * scale,
                        world.width() * scale);
  std::cout << "wrote " << out << " (" << world.height() << "x" << world.width() << ", setup " << setup_name
            << ", seed " << seed << ", step " << world.step() << ")\n";
  return 0;
}

// Frames in a grid (10 per row), every `every`-th frame, upscaled by `scale`.
void WriteStrip(const std::string& path, const std::vector<std::vector<uint8_t>>& frames, int h, int w, int every,
                int scale) {
  std::vector<const std::vector<uint8_t>*> picked;
  for (size_t i = 0; i < frames.size(); i += static_cast<size_t>(every)) picked.push_back(&frames[i]);
  const int per_row = 10, gap = 2;
  const int rows = static_cast<int>((picked.size() + per_row - 1) / per_row);
  const int cols = std::min<int>(per_row, static_cast<int>(picked.size()));
  const int fh = h * scale, fw = w * scale;
  const int sh = rows * (fh + gap), sw = cols * (fw + gap);
  std::vector<uint8_t> sheet(static_cast<size_t>(sh) * sw * 3, 255);
  for (size_t i = 0; i < picked.size(); ++i) {
    const auto img = Upscale(*picked[i], h, w, scale);
    const int oy = static_cast<int>(i / per_row) * (fh + gap), ox = static_cast<int>(i % per_row) * (fw + gap);
    for (int y = 0; y < fh; ++y) {
      std::copy(img.begin() + static_cast<size_t>(y) * fw * 3, img.begin() + static_cast<size_t>(y + 1) * fw * 3,
                sheet.begin() + (static_cast<size_t>(oy + y) * sw + ox) * 3);
    }
  }
  lift::image::WritePng(path, sheet, sh, sw);
}

int CmdDemo(const std::string& task_name, uint32_t seed, uint64_t episode_seed, const std::string& size,
            const std::string& policy, int delay_cs, const std::string& out, const std::string& frames_dir,
            int steps_after, const std::string& strip, int strip_every, int scale) {
  EpisodeOptions eo;
  eo.setup = ParseSetup(task_name);
  eo.task = eo.setup;
  const ScriptedPolicy scripted = ParseScriptedPolicy(policy);
  eo.kind = scripted.kind;
  eo.agent_style = scripted.style;
  eo.world_seed = seed;
  eo.episode_seed = episode_seed;
  eo.agent_seed = episode_seed;
  eo.steps_after_success = steps_after;
  eo.world = MakeOptions(size, 200);
  const EpisodeRecord rec = RunEpisode(eo);
  lift::image::GifWriter gif(out, eo.world.height, eo.world.width);
  for (size_t i = 0; i < rec.frames.size(); ++i) {
    gif.AddFrame(rec.frames[i], delay_cs);
    if (!frames_dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof(name), "/frame_%04zu.png", i);
      lift::image::WritePng(frames_dir + name, rec.frames[i], eo.world.height, eo.world.width);
    }
  }
  gif.Close();
  if (!strip.empty()) {
    if (strip_every < 1 || scale < 1 || scale > 16) throw std::invalid_argument("bad --strip-every or --scale");
    WriteStrip(strip, rec.frames, eo.world.height, eo.world.width, strip_every, scale);
  }
  std::cout << "agent " << rec.agent_name << ", task " << task_name << " (\"" << HumanInstruction(eo.task)
            << "\"), seed " << seed << "\n";
  for (const Event& e : rec.events) {
    std::cout << "  step " << e.step << ": " << e.kind << " " << e.subject
              << (e.object.empty() ? "" : " -> " + e.object) << "\n";
  }
  std::cout << "steps " << rec.actions.size() << ", success " << (rec.success ? "yes" : "no");
  if (rec.first_success_step >= 0) std::cout << " (at step " << rec.first_success_step << ")";
  std::cout << "\nwrote " << out << " (" << rec.frames.size() << " frames)\n";
  return 0;
}

// All 8 setups side by side (2 rows of 4), after `steps` policy steps.
int CmdSheet(uint32_t seed, uint64_t episode_seed, const std::string& size, const std::string& policy, int steps,
             int scale, const std::string& out) {
  const ScriptedPolicy scripted = ParseScriptedPolicy(policy);
  if (scale < 1 || scale > 16) throw std::invalid_argument("--scale must be in [1, 16]");
  const WorldOptions o = MakeOptions(size, std::max(steps + 1, 200));
  const int h = o.height * scale, w = o.width * scale, gap = 2;
  const int sh = 2 * h + gap, sw = 4 * w + 3 * gap;
  std::vector<uint8_t> sheet(static_cast<size_t>(sh) * sw * 3, 255);
  for (int i = 0; i < kNumSetups; ++i) {
    const Setup setup = AllSetups()[i];
    World world(o);
    world.Reset(setup, seed, episode_seed);
    ScriptedAgent agent(scripted.kind, setup, episode_seed, scripted.style);
    for (int k = 0; k < steps && !world.done(); ++k) {
      auto r = world.Step(agent.Act(world));
      if (!r.ok()) throw std::runtime_error(r.status().ToString());
    }
    const auto img = Upscale(world.RenderFrame(), o.height, o.width, scale);
    const int oy = (i / 4) * (h + gap), ox = (i % 4) * (w + gap);
    for (int y = 0; y < h; ++y) {
      std::copy(img.begin() + static_cast<size_t>(y) * w * 3, img.begin() + static_cast<size_t>(y + 1) * w * 3,
                sheet.begin() + (static_cast<size_t>(oy + y) * sw + ox) * 3);
    }
  }
  lift::image::WritePng(out, sheet, sh, sw);
  std::cout << "wrote " << out << " (8 setups: ";
  for (int i = 0; i < kNumSetups; ++i) std::cout << (i ? ", " : "") << SetupNames()[i];
  std::cout << ")\n";
  return 0;
}

// Every species at 4 blocks: rows day side, day front, night side, night
// front; columns cow, sheep, chicken, pig, horse, spider, zombie.
int CmdZoo(int scale, const std::string& out) {
  if (scale < 1 || scale > 16) throw std::invalid_argument("--scale must be in [1, 16]");
  const int h = 64 * scale, w = 64 * scale, gap = 2;
  const int cols = kNumSpecies, rows = 4;
  const int sh = rows * (h + gap), sw = cols * (w + gap);
  std::vector<uint8_t> sheet(static_cast<size_t>(sh) * sw * 3, 255);
  for (int night = 0; night < 2; ++night) {
    for (int sp = 0; sp < kNumSpecies; ++sp) {
      for (int view = 0; view < 2; ++view) {
        World world;
        world.Reset(night ? Setup::kKillZombie : Setup::kKillCow, 171529, 0);
        const auto& a = world.agent();
        const int i = world.AddEntity(static_cast<Species>(sp), a.x + 0.5f, a.z + 4.0f, view == 0 ? 90.0f : 180.0f);
        if (i < 0) throw std::runtime_error("cannot place entity");
        std::vector<uint8_t> img = world.RenderFrame();
        img = Upscale(img, 64, 64, scale);
        const int oy = (night * 2 + view) * (h + gap), ox = sp * (w + gap);
        for (int y = 0; y < h; ++y) {
          std::copy(img.begin() + static_cast<size_t>(y) * w * 3, img.begin() + static_cast<size_t>(y + 1) * w * 3,
                    sheet.begin() + (static_cast<size_t>(oy + y) * sw + ox) * 3);
        }
      }
    }
  }
  lift::image::WritePng(out, sheet, sh, sw);
  std::cout << "wrote " << out
            << " (columns cow, sheep, chicken, pig, horse, spider, zombie; rows day side, day front, night side, night "
               "front)\n";
  return 0;
}

int CmdScene(const std::string& setup_name, uint32_t seed, uint64_t episode_seed) {
  const Setup setup = ParseSetup(setup_name);
  World world;
  world.Reset(setup, seed, episode_seed);
  const SceneDescription d = world.DescribeScene();
  std::cout << d.ToPrompt() << "\n";
  std::cout << "(" << (d.night ? "night" : "day") << ", biome " << BiomeName(SetupBiome(setup)) << "; ";
  for (size_t i = 0; i < d.entities_faced.size(); ++i) {
    std::cout << (i ? ", " : "") << d.entities_faced[i] << " at "
              << static_cast<int>(d.entity_distances[i] * 10) / 10.0;
  }
  std::cout << ")\n";
  return 0;
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

// Steps per second of thread CPU time (robust on a loaded machine); the wall
// clock rate goes to *wall_rate.
double BenchOnce(std::vector<World>& worlds, bool render, double seconds, uint64_t* steps_out, double* wall_rate) {
  const int k = static_cast<int>(worlds.size());
  std::vector<uint8_t> frame(static_cast<size_t>(worlds[0].height()) * worlds[0].width() * 3);
  uint64_t rng = 12345;
  uint64_t steps = 0;
  int reset_index = 0;
  const auto& names = AllSetups();
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ThreadCpuSeconds();
  double elapsed = 0;
  uint32_t checksum = 0;
  while (elapsed < seconds) {
    for (int batch = 0; batch < 256; ++batch) {
      for (int i = 0; i < k; ++i) {
        World& w = worlds[i];
        if (w.done()) {
          const Setup s = names[reset_index % names.size()];
          w.Reset(s, TrainingWorldSeeds(1, s)[(reset_index / names.size()) % 5], reset_index);
          ++reset_index;
        }
        rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
        const auto r = w.Step(static_cast<uint16_t>((rng >> 33) % NumActions()));
        if (!r.ok()) throw std::runtime_error(r.status().ToString());
        if (render) {
          w.Render(frame.data());
          checksum += frame[frame.size() / 2];
        }
        ++steps;
      }
    }
    elapsed = ThreadCpuSeconds() - cpu_start;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (checksum == 1) std::cout << "";  // keeps the render from being optimised away
  *steps_out = steps;
  *wall_rate = steps / wall;
  return steps / elapsed;
}

// Per-task success of a scripted policy over `seeds` evaluation world seeds
// (the scripted-demonstrator table of docs/world.md).
int CmdSuccess(const std::string& policy, int seeds, uint64_t rng_seed) {
  if (seeds < 1 || seeds > 1000) throw std::invalid_argument("--seeds must be in [1, 1000]");
  const ScriptedPolicy scripted = ParseScriptedPolicy(policy);
  const std::vector<uint32_t> world_seeds = EvaluationWorldSeeds(seeds, rng_seed);
  std::printf("lift-world success: policy %s, %d evaluation world seeds (rng %llu), 200-step episodes\n",
              policy.c_str(), seeds, static_cast<unsigned long long>(rng_seed));
  std::printf("  %-14s %9s %22s\n", "task", "success", "first success (median)");
  int total = 0;
  for (Setup task : AllSetups()) {
    int ok = 0;
    std::vector<int> first;
    for (int i = 0; i < seeds; ++i) {
      EpisodeOptions eo;
      eo.setup = task;
      eo.task = task;
      eo.kind = scripted.kind;
      eo.agent_style = scripted.style;
      eo.world_seed = world_seeds[static_cast<size_t>(i)];
      eo.episode_seed = static_cast<uint64_t>(i);
      eo.agent_seed = static_cast<uint64_t>(i);
      eo.record_frames = false;
      eo.steps_after_success = scripted.kind == AgentKind::kDemo ? 0 : -1;
      const EpisodeRecord r = RunEpisode(eo);
      ok += r.success;
      if (r.success) first.push_back(r.first_success_step);
    }
    total += ok;
    std::string median = "-";
    if (!first.empty()) {
      std::sort(first.begin(), first.end());
      median = "step " + std::to_string(first[first.size() / 2]);
    }
    std::printf("  %-14s %5d/%-3d %22s\n", SetupName(task).c_str(), ok, seeds, median.c_str());
  }
  std::printf("  %-14s %5.3f\n", "mean", static_cast<double>(total) / (seeds * kNumSetups));
  return 0;
}

int CmdBench(const std::string& size, int envs, double seconds, bool no_hud) {
  if (envs < 1) throw std::invalid_argument("--envs must be >= 1");
  WorldOptions o = MakeOptions(size, 200);
  o.render_hud = !no_hud;
  std::vector<World> worlds;
  for (int i = 0; i < envs; ++i) {
    worlds.emplace_back(o);
    worlds.back().Reset(AllSetups()[i % kNumSetups], TrainingWorldSeeds(1, Setup::kMilkCow)[i % 5], i);
  }
  uint64_t n1 = 0, n2 = 0;
  double wall1 = 0, wall2 = 0;
  const double with = BenchOnce(worlds, true, seconds, &n1, &wall1);
  const double without = BenchOnce(worlds, false, seconds, &n2, &wall2);
  std::printf("lift-world bench: size %dx%d (HxW), %d env(s), 1 thread, random actions, resets included%s\n", o.height,
              o.width, envs, no_hud ? ", no HUD" : "");
  std::printf("  with rendering:    %10.0f steps/s per core (thread CPU time; wall %.0f/s, %llu steps)\n", with, wall1,
              static_cast<unsigned long long>(n1));
  std::printf("  without rendering: %10.0f steps/s per core (thread CPU time; wall %.0f/s, %llu steps)\n", without,
              wall2, static_cast<unsigned long long>(n2));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lift-world: the embedded voxel world (render, sheet, demo, zoo, scene, success, bench)"};
  app.set_version_flag("--version", std::string("lift-world ") + LIFT_VERSION);
  app.require_subcommand(1);
  std::string log_level;
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error");

  std::string setup_name, size = "64x64", out, policy = "demo", frames_dir, strip;
  uint32_t seed = 171529;
  uint64_t episode_seed = 0;
  int steps = 0, envs = 1, delay_cs = 10, steps_after = 8, scale = 1, strip_every = 1;
  double seconds = 2.0;

  auto* render = app.add_subcommand("render", "write one first-person frame as PNG");
  render->add_option("--setup", setup_name, "setup name (milk_cow, ...)")->required();
  render->add_option("--seed", seed, "world seed")->capture_default_str();
  render->add_option("--episode-seed", episode_seed, "episode seed (entity placement)")->capture_default_str();
  render->add_option("--size", size, "HxW, e.g. 64x64 or 160x256")->capture_default_str();
  render->add_option("--steps", steps, "run the policy this many steps first")->capture_default_str();
  render->add_option("--policy", policy, "demo|demo-close|play|near-miss|near-miss-close (with --steps)")
      ->capture_default_str();
  render->add_option("--scale", scale, "nearest-neighbour upscale factor for viewing")->capture_default_str();
  render->add_option("--out", out, "output PNG")->required();

  auto* sheet = app.add_subcommand("sheet", "all 8 setups in one PNG (2 rows of 4)");
  sheet->add_option("--seed", seed, "world seed")->capture_default_str();
  sheet->add_option("--episode-seed", episode_seed, "episode seed")->capture_default_str();
  sheet->add_option("--size", size, "HxW")->capture_default_str();
  sheet->add_option("--steps", steps, "run the policy this many steps first")->capture_default_str();
  sheet->add_option("--policy", policy, "demo|demo-close|play|near-miss|near-miss-close")->capture_default_str();
  sheet->add_option("--scale", scale, "upscale factor")->capture_default_str();
  sheet->add_option("--out", out, "output PNG")->required();

  auto* demo = app.add_subcommand("demo", "record a scripted episode as animated GIF");
  demo->add_option("--task", setup_name, "task (= setup) name")->required();
  demo->add_option("--seed", seed, "world seed")->capture_default_str();
  demo->add_option("--episode-seed", episode_seed, "episode and agent seed")->capture_default_str();
  demo->add_option("--policy", policy, "demo|demo-close|play|near-miss|near-miss-close")->capture_default_str();
  demo->add_option("--size", size, "HxW")->capture_default_str();
  demo->add_option("--delay-cs", delay_cs, "GIF frame delay, 1/100 s")->capture_default_str();
  demo->add_option("--steps-after-success", steps_after, "stop this many steps after success (-1: run to 200)")
      ->capture_default_str();
  demo->add_option("--frames-dir", frames_dir, "also write every frame as PNG into this folder");
  demo->add_option("--strip", strip, "also write a PNG grid of the frames (for viewing)");
  demo->add_option("--strip-every", strip_every, "every k-th frame in the strip")->capture_default_str();
  demo->add_option("--scale", scale, "upscale factor of the strip")->capture_default_str();
  demo->add_option("--out", out, "output GIF")->required();

  auto* zoo = app.add_subcommand("zoo", "every species side and front, day and night, in one PNG");
  zoo->add_option("--scale", scale, "upscale factor")->capture_default_str();
  zoo->add_option("--out", out, "output PNG")->required();

  auto* scene = app.add_subcommand("scene", "print the lidar scene description");
  scene->add_option("--setup", setup_name, "setup name")->required();
  scene->add_option("--seed", seed, "world seed")->capture_default_str();
  scene->add_option("--episode-seed", episode_seed, "episode seed")->capture_default_str();

  int seeds = 20;
  uint64_t rng_seed = 1234;
  auto* success = app.add_subcommand("success", "per-task success of a scripted policy over evaluation seeds");
  success->add_option("--policy", policy, "demo | demo-close | near-miss | near-miss-close | play")
      ->capture_default_str();
  success->add_option("--seeds", seeds, "evaluation world seeds per task")->capture_default_str();
  success->add_option("--rng-seed", rng_seed, "seed of the evaluation world-seed draw")->capture_default_str();

  auto* bench = app.add_subcommand("bench", "steps/s on one thread, with and without rendering");
  bench->add_option("--size", size, "HxW")->capture_default_str();
  bench->add_option("--envs", envs, "number of world instances stepped round-robin")->capture_default_str();
  bench->add_option("--seconds", seconds, "CPU seconds per measurement")->capture_default_str();
  bool no_hud = false;
  bench->add_flag("--no-hud", no_hud, "render without the HUD");

  CLI11_PARSE(app, argc, argv);
  try {
    lift::LogOptions lo;
    lo.role = "world";
    lo.level = log_level;
    lift::InitLogging(lo);
    if (render->parsed()) return CmdRender(setup_name, seed, episode_seed, size, policy, steps, scale, out);
    if (sheet->parsed()) return CmdSheet(seed, episode_seed, size, policy, steps, scale, out);
    if (demo->parsed()) {
      return CmdDemo(setup_name, seed, episode_seed, size, policy, delay_cs, out, frames_dir, steps_after, strip,
                     strip_every, scale);
    }
    if (scene->parsed()) return CmdScene(setup_name, seed, episode_seed);
    if (zoo->parsed()) return CmdZoo(scale, out);
    if (success->parsed()) return CmdSuccess(policy, seeds, rng_seed);
    if (bench->parsed()) return CmdBench(size, envs, seconds, no_hud);
  } catch (const std::invalid_argument& e) {
    std::cerr << "lift-world: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "lift-world: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
