#include "lift/eval/calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>

#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/image_io.h"
#include "lift/common/logging.h"
#include "lift/eval/net_policy.h"
#include "lift/policy/policy.h"
#include "lift/policy/record.h"
#include "lift/reward/scoring.h"
#include "lift/reward/video_text_model.h"
#include "lift/world/scripted_agent.h"
#include "lift/world/setup.h"
#include "run_config.pb.h"

namespace lift::eval {
namespace {

namespace w = lift::world;
using lift::reward::Agreement;
using lift::reward::ScoredEpisode;

// One whole episode: frames[0] after Reset, frames[t+1] after action t.
struct RecordedEpisode {
  w::Setup setup = w::Setup::kMilkCow;
  std::string source;
  bool success = false;
  int first_success_step = -1;
  std::vector<w::Event> events;  // for the episodes.csv diagnostics only
  int num_frames = 0;
  std::vector<uint8_t> frames;
};

struct Job {
  w::Setup setup;
  uint32_t world_seed;
  uint64_t episode_seed;
};

uint64_t EpisodeSeed(uint64_t seed, int setup, int i, const char* kind) {
  return lift::Hash64(fmt::format("calibrate/{}/{}/{}/{}", seed, setup, i, kind));
}

// The prior (adapters off, no instruction) in K worlds at once, each episode
// to the time limit or death, every frame kept.
std::vector<RecordedEpisode> RecordPriorRollouts(const std::string& prior_path, const std::vector<Job>& jobs,
                                                 const w::WorldOptions& world, int num_envs, uint64_t seed) {
  LoadedPolicy loaded = LoadPolicyCheckpoint(prior_path);
  loaded.net->eval();
  std::vector<lift::policy::RecordJob> record_jobs;
  for (const Job& j : jobs) record_jobs.push_back({j.setup, j.world_seed, j.episode_seed});
  std::vector<RecordedEpisode> out;
  for (auto& r : lift::policy::RecordRollouts(loaded.net, record_jobs, world, num_envs, seed)) {
    RecordedEpisode e;
    e.setup = r.job.setup;
    e.source = "prior";
    e.success = r.success;
    e.first_success_step = r.first_success_step;
    e.events = std::move(r.events);
    e.num_frames = r.num_frames;
    e.frames = std::move(r.frames);
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<RecordedEpisode> RecordScripted(const std::vector<Job>& jobs, w::AgentKind kind,
                                            const w::WorldOptions& world) {
  std::vector<RecordedEpisode> out;
  for (const Job& j : jobs) {
    w::EpisodeOptions o;
    o.setup = j.setup;
    o.task = j.setup;
    o.kind = kind;
    o.world_seed = j.world_seed;
    o.episode_seed = j.episode_seed;
    o.agent_seed = j.episode_seed ^ 0x9e3779b97f4a7c15ull;
    o.record_frames = true;
    o.steps_after_success = -1;  // keep acting after success, as a policy does
    o.world = world;
    w::EpisodeRecord rec = w::RunEpisode(o);
    RecordedEpisode e;
    e.setup = j.setup;
    e.source = w::AgentKindName(kind);
    e.success = rec.first_success_step >= 0 || rec.success;
    e.first_success_step = rec.first_success_step;
    e.events = std::move(rec.events);
    e.num_frames = int(rec.frames.size());
    for (const auto& f : rec.frames) e.frames.insert(e.frames.end(), f.begin(), f.end());
    out.push_back(std::move(e));
  }
  return out;
}

// Raw score of every step (window ending at s_{t+1}), as the reward server.
// `logits_of_every_setup` non-null: also the logit score of each step against
// every setup's instruction (rows of `text`, setup order), row-major [T x S].
std::vector<float> ScoreEpisode(lift::reward::VideoTextModel& model, const RecordedEpisode& e,
                                const w::WorldOptions& world, const torch::Tensor& candidates,
                                lift::config::RewardScore kind, const torch::Tensor& text,
                                std::vector<float>* logits_of_every_setup) {
  const int h = model.window();
  const size_t bytes = size_t(world.height) * world.width * 3;
  std::vector<uint8_t> padded;
  padded.reserve(size_t(e.num_frames + h - 1) * bytes);
  for (int i = 0; i < h - 1; ++i) padded.insert(padded.end(), e.frames.begin(), e.frames.begin() + long(bytes));
  padded.insert(padded.end(), e.frames.begin(), e.frames.end());
  const torch::Tensor video =
      lift::reward::EncodeSegmentWindows(model, {{padded.data(), e.num_frames, world.height, world.width}});
  const torch::Tensor scores = kind == lift::config::SCORE_LOGIT
                                   ? lift::reward::LogitScores(video, candidates[0], model.LogitScale())
                                   : lift::reward::SoftmaxScores(video, candidates, model.LogitScale());
  const torch::Tensor s = scores.to(torch::kFloat32).contiguous();
  std::vector<float> raw(size_t(e.num_frames - 1));
  for (int t = 0; t + 1 < e.num_frames; ++t) raw[size_t(t)] = s[t + 1].item<float>();
  if (logits_of_every_setup != nullptr) {
    const torch::Tensor all =
        video.matmul(text.t()).mul(model.LogitScale()).to(torch::kFloat32).slice(0, 1).contiguous();
    logits_of_every_setup->assign(all.data_ptr<float>(), all.data_ptr<float>() + all.numel());
  }
  return raw;
}

// What happened in an episode, for episodes.csv: the outcome events
// ("kill:zombie@57 death:agent@120") and how often the agent hit and was hurt.
struct EpisodeNotes {
  int first_success_step = -1;
  std::string outcomes;
  int hits = 0;
  int hurts = 0;
};

EpisodeNotes SummarizeEvents(const RecordedEpisode& e) {
  EpisodeNotes n;
  n.first_success_step = e.first_success_step;
  for (const w::Event& ev : e.events) {
    if (ev.kind == "hit") {
      ++n.hits;
    } else if (ev.kind == "hurt") {
      ++n.hurts;
    } else if (ev.kind != "dig" && ev.kind != "pickup") {
      if (!n.outcomes.empty()) n.outcomes += ' ';
      n.outcomes += fmt::format("{}:{}@{}", ev.kind, ev.object.empty() ? ev.subject : ev.object, ev.step);
    }
  }
  return n;
}

// 24 frames around `key` (clamped to the episode) in a 6x4 grid, each
// scaled 2x, so a disagreement can be looked at without a GIF viewer.
void WriteContactSheet(const std::string& path, const RecordedEpisode& e, int key, const w::WorldOptions& world) {
  constexpr int kCols = 6, kRows = 4, kScale = 2;
  const int fh = world.height, fw = world.width;
  const int first = std::clamp(key - kCols * kRows / 2, 0, std::max(0, e.num_frames - kCols * kRows));
  const int sheet_w = kCols * fw * kScale, sheet_h = kRows * fh * kScale;
  std::vector<uint8_t> sheet(size_t(sheet_h) * sheet_w * 3, 0);
  const size_t frame_bytes = size_t(fh) * fw * 3;
  for (int k = 0; k < kCols * kRows && first + k < e.num_frames; ++k) {
    const uint8_t* f = e.frames.data() + size_t(first + k) * frame_bytes;
    const int x0 = (k % kCols) * fw * kScale, y0 = (k / kCols) * fh * kScale;
    for (int y = 0; y < fh * kScale; ++y) {
      for (int x = 0; x < fw * kScale; ++x) {
        const uint8_t* src = f + (size_t(y / kScale) * fw + size_t(x / kScale)) * 3;
        std::copy(src, src + 3, sheet.data() + (size_t(y0 + y) * sheet_w + size_t(x0 + x)) * 3);
      }
    }
  }
  lift::image::WritePng(path, sheet, sheet_h, sheet_w);
}

std::string F(double v, int digits = 2) {
  return std::isnan(v) ? std::string("n/a") : fmt::format("{:.{}f}", v, digits);
}

std::string AgreementRow(const std::string& name, const Agreement& a) {
  return fmt::format("| {} | {} | {} | {} | {} | {} |\n", name, a.episodes(), a.successes(), a.rewarded(),
                     F(a.recall()), F(a.precision()));
}

}  // namespace

std::vector<Agreement> PriorAgreement(const std::vector<ScoredEpisode>& episodes,
                                      const lift::reward::StabilizationOptions& options) {
  std::vector<ScoredEpisode> prior;
  for (const auto& e : episodes) {
    if (e.source == "prior") prior.push_back(e);
  }
  return lift::reward::MeasureAgreement(prior, options, w::kNumSetups);
}

CalibrationRun RunCalibration(const lift::config::RunConfig& cfg, const CalibrationRunOptions& o) {
  if (o.prior_path.empty()) throw std::invalid_argument("calibrate: --prior PATH is required");
  if (o.prior_episodes_per_setup < 1) throw std::invalid_argument("calibrate: --prior-episodes must be >= 1");
  auto log = lift::Log("eval");
  w::WorldOptions world;
  world.height = int(cfg.world().height());
  world.width = int(cfg.world().width());
  world.max_steps = int(cfg.world().max_steps());
  const int training_seed = int(cfg.world().training_seed());

  std::vector<Job> prior_jobs, scripted_jobs;
  for (w::Setup s : w::AllSetups()) {
    const auto& seeds = w::TrainingWorldSeeds(training_seed, s);
    for (int i = 0; i < o.prior_episodes_per_setup; ++i) {
      prior_jobs.push_back({s, seeds[size_t(i) % seeds.size()], EpisodeSeed(o.seed, int(s), i, "prior")});
    }
    for (int i = 0; i < o.scripted_episodes_per_setup; ++i) {
      scripted_jobs.push_back({s, seeds[size_t(i) % seeds.size()], EpisodeSeed(o.seed, int(s), i, "scripted")});
    }
  }
  log->info("calibrate: {} prior rollouts and {} x 3 scripted episodes ({} steps each at most)", prior_jobs.size(),
            scripted_jobs.size(), world.max_steps);
  std::vector<RecordedEpisode> recorded = RecordPriorRollouts(o.prior_path, prior_jobs, world, o.parallel_envs, o.seed);
  for (w::AgentKind kind : {w::AgentKind::kDemo, w::AgentKind::kNearMiss, w::AgentKind::kPlay}) {
    auto more = RecordScripted(scripted_jobs, kind, world);
    for (auto& e : more) recorded.push_back(std::move(e));
  }

  const std::string model_path = RewardModelPath(cfg);
  auto model = lift::reward::LoadRewardModel(model_path, cfg.reward());
  torch::NoGradGuard no_grad;
  std::vector<std::string> texts;
  for (w::Setup s : w::AllSetups()) texts.push_back(w::HumanInstruction(s));
  torch::Tensor text = model->EncodeText(texts).to(torch::kFloat32);
  text = text / text.norm(2, 1, true).clamp_min(1e-12);
  const auto kind = cfg.reward().score();

  CalibrationRun run;
  std::vector<EpisodeNotes> notes;
  std::ostringstream scores_csv;
  if (o.write_scores) {
    scores_csv << "episode,task,source,success,step";
    for (const std::string& name : w::SetupNames()) scores_csv << ",logit_" << name;
    scores_csv << "\n";
  }
  for (const RecordedEpisode& e : recorded) {
    notes.push_back(SummarizeEvents(e));
    // Row 0 the setup's instruction, then the other setups' (softmax negatives).
    std::vector<int64_t> order = {int64_t(e.setup)};
    for (int c = 0; c < w::kNumSetups; ++c) {
      if (c != int(e.setup)) order.push_back(c);
    }
    const torch::Tensor candidates = text.index_select(0, torch::tensor(order));
    ScoredEpisode s;
    s.task = int(e.setup);
    s.success = e.success;
    s.source = e.source;
    std::vector<float> logits;
    s.raw = ScoreEpisode(*model, e, world, candidates, kind, text, o.write_scores ? &logits : nullptr);
    if (o.write_scores) {
      const size_t steps = s.raw.size();
      for (size_t t = 0; t < steps; ++t) {
        scores_csv << run.episodes.size() << "," << w::SetupNames()[size_t(e.setup)] << "," << e.source << ","
                   << (e.success ? 1 : 0) << "," << t;
        for (int c = 0; c < w::kNumSetups; ++c) scores_csv << "," << logits[t * w::kNumSetups + size_t(c)];
        scores_csv << "\n";
      }
    }
    run.episodes.push_back(std::move(s));
  }
  // Frames are kept only where a disagreement may be written (the prior's).
  for (RecordedEpisode& e : recorded) {
    if (o.disagreements_per_task <= 0 || e.source != "prior") std::vector<uint8_t>().swap(e.frames);
  }

  lift::reward::CalibrationOptions co;
  run.result = lift::reward::CalibrateStabilization(run.episodes, co);
  run.prior = PriorAgreement(run.episodes, run.result.options);

  // The configured values, for comparison.
  lift::reward::StabilizationOptions configured;
  configured.a = cfg.reward().stabilization().a();
  configured.b = cfg.reward().stabilization().b();
  configured.window = int(cfg.reward().stabilization().window());
  configured.enabled = true;
  const auto prior_configured = PriorAgreement(run.episodes, configured);

  const auto& r = run.result;
  std::ostringstream md;
  md << "# Reward calibration (`lift-eval calibrate`)\n\n"
     << "- reward model: `" << model_path << "` (" << model->name() << "), score "
     << lift::config::RewardScore_Name(kind) << "\n"
     << "- prior: `" << o.prior_path << "`\n"
     << "- episodes: " << run.episodes.size() << " on the training world seeds (training seed " << training_seed
     << "), " << world.max_steps << " steps each at most, success does not end them: " << prior_jobs.size()
     << " prior rollouts, " << scripted_jobs.size() << " each of demo (keeps acting after success), "
     << "near-miss and play; instruction = the setup's human instruction\n\n"
     << "## Chosen values\n\n"
     << fmt::format(
            "**W = {}, b = {:.4g}, a = {:.4g}**: {} of 8 tasks meet recall >= {} and precision >= {} "
            "on all episodes (mean F1 {:.3f}).\n\n",
            r.options.window, r.options.b, r.options.a, r.chosen.tasks_meeting_targets, co.target_recall,
            co.target_precision, r.chosen.mean_f1)
     << "```\nreward { stabilization { window: " << r.options.window << " b: " << fmt::format("{:.6g}", r.options.b)
     << " a: " << fmt::format("{:.6g}", r.options.a) << " } }\n```\n\n"
     << "Best offset per window:\n\n| W | b | tasks meeting targets | mean F1 | mean recall | mean precision |\n"
     << "|---|---|---|---|---|---|\n";
  for (const auto& c : r.best_per_window) {
    md << fmt::format("| {} | {:.4g} | {} | {:.3f} | {:.2f} | {:.2f} |\n", c.window, c.b, c.tasks_meeting_targets,
                      c.mean_f1, c.mean_recall, c.mean_precision);
  }
  md << "\n## Per task: rollouts of the prior (the target)\n\n"
     << "| task | episodes | successes | rewarded | recall | precision |\n|---|---|---|---|---|---|\n";
  Agreement prior_all, configured_all;
  for (int t = 0; t < w::kNumSetups; ++t) {
    md << AgreementRow(w::SetupNames()[size_t(t)], run.prior[size_t(t)]);
    prior_all.Merge(run.prior[size_t(t)]);
    configured_all.Merge(prior_configured[size_t(t)]);
  }
  md << AgreementRow("**all**", prior_all) << "\n"
     << fmt::format(
            "With the configured values (W = {}, b = {:.4g}) the prior's rollouts give recall {} and "
            "precision {}.\n\n",
            configured.window, configured.b, F(configured_all.recall()), F(configured_all.precision()))
     << "## Per task: every episode (prior, demo, near-miss, play)\n\n"
     << "| task | episodes | successes | rewarded | recall | precision |\n|---|---|---|---|---|---|\n";
  for (int t = 0; t < w::kNumSetups; ++t) md << AgreementRow(w::SetupNames()[size_t(t)], r.per_task[size_t(t)]);
  md << AgreementRow("**all**", r.all) << "\n"
     << "The simulator's success only judges the calibration; it is never a reward.\n";

  std::ostringstream csv;
  csv << "task,source,success,max_trailing_mean,stabilized_return,first_success_step,max_step,hits,hurts,"
         "events\n";
  // Per episode at the picked values, for the CSV and the disagreements.
  std::vector<bool> earned(run.episodes.size());
  std::vector<int> peak_step(run.episodes.size());
  for (size_t i = 0; i < run.episodes.size(); ++i) {
    const ScoredEpisode& e = run.episodes[i];
    const EpisodeNotes& n = notes[i];
    const lift::reward::TrailingMeanPeak peak = lift::reward::PeakTrailingMean(e.raw, r.options.window);
    const std::vector<float> stabilized = lift::reward::StabilizeEpisode(e.raw, r.options);
    earned[i] = lift::reward::EarnsReward(stabilized);
    peak_step[i] = peak.index + 1;
    double ret = 0;
    for (float x : stabilized) ret += x;
    csv << w::SetupNames()[size_t(e.task)] << "," << e.source << "," << (e.success ? 1 : 0) << "," << peak.value << ","
        << ret << "," << n.first_success_step << "," << peak_step[i] << "," << n.hits << "," << n.hurts << ","
        << n.outcomes << "\n";
  }
  lift::MakeDirs(o.out_dir);
  if (o.disagreements_per_task > 0) {
    const std::string dir = o.out_dir + "/disagreements";
    lift::MakeDirs(dir);
    std::vector<int> written(w::kNumSetups, 0);
    // Missed successes first (pass 0), then rewarded failures (pass 1).
    for (int pass = 0; pass < 2; ++pass) {
      for (size_t i = 0; i < run.episodes.size(); ++i) {
        const ScoredEpisode& e = run.episodes[i];
        if (e.source != "prior" || written[size_t(e.task)] >= o.disagreements_per_task) continue;
        if (earned[i] == e.success || e.success != (pass == 0)) continue;
        const int key = e.success ? notes[i].first_success_step : peak_step[i];
        const std::string stem = fmt::format("{}/{}_{}_{}_step{}", dir, w::SetupNames()[size_t(e.task)], i,
                                             e.success ? "missed_success" : "rewarded_failure", key);
        const RecordedEpisode& rec = recorded[i];
        lift::image::GifWriter gif(stem + ".gif", world.height, world.width);
        for (int f = 0; f < rec.num_frames; ++f)
          gif.AddFrame(rec.frames.data() + size_t(f) * world.height * world.width * 3);
        gif.Close();
        WriteContactSheet(stem + ".png", rec, key, world);
        ++written[size_t(e.task)];
      }
    }
    log->info("calibrate: disagreements written to {}", dir);
  }
  run.report_path = o.out_dir + "/report.md";
  run.snippet_path = o.out_dir + "/calibration.textproto";
  lift::WriteFileAtomic(run.report_path, md.str());
  lift::WriteFileAtomic(o.out_dir + "/episodes.csv", csv.str());
  if (o.write_scores) lift::WriteFileAtomic(o.out_dir + "/scores.csv", scores_csv.str());
  lift::WriteFileAtomic(run.snippet_path,
                        fmt::format("# lift-eval calibrate ({}), {} episodes\nreward {{ stabilization {{ "
                                    "window: {} b: {:.6g} a: {:.6g} }} }}\n",
                                    model_path, run.episodes.size(), r.options.window, r.options.b, r.options.a));
  log->info("calibrate: W {} b {:.4g} a {:.4g}; prior rollouts recall {} precision {} ({} successes); -> {}",
            r.options.window, r.options.b, r.options.a, F(prior_all.recall()), F(prior_all.precision()),
            prior_all.successes(), run.report_path);
  return run;
}

}  // namespace lift::eval
