#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/reward/captions.h"
#include "lift/reward/clip_data.h"
#include "lift/reward/scoring.h"
#include "lift/reward/stabilization.h"
#include "lift/reward/vlm_tools.h"

namespace lift::reward {
namespace {

using lift::world::Setup;

// P(pos > neg) + 0.5 P(pos == neg), by ranks.
double RocAuc(const std::vector<double>& pos, const std::vector<double>& neg) {
  if (pos.empty() || neg.empty()) return std::nan("");
  std::vector<std::pair<double, int>> all;
  for (double p : pos) all.emplace_back(p, 1);
  for (double n : neg) all.emplace_back(n, 0);
  std::sort(all.begin(), all.end());
  double rank_sum = 0;
  for (size_t i = 0; i < all.size();) {
    size_t j = i;
    while (j < all.size() && all[j].first == all[i].first) ++j;
    const double avg_rank = (i + 1 + j) / 2.0;  // 1-based average rank of ties
    for (size_t k = i; k < j; ++k) {
      if (all[k].second == 1) rank_sum += avg_rank;
    }
    i = j;
  }
  const double np = static_cast<double>(pos.size()), nn = static_cast<double>(neg.size());
  return (rank_sum - np * (np + 1) / 2) / (np * nn);
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double idx = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(idx));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (v[hi] - v[lo]) * (idx - static_cast<double>(lo));
}

std::string Trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

std::string F(double v, int digits = 3) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

std::vector<std::pair<int, std::string>> ReadInstructionsCsv(const std::string& path) {
  Result<std::string> text = ReadFile(path);
  if (!text.ok()) throw std::invalid_argument("--instructions: " + text.status().ToString());
  std::vector<std::pair<int, std::string>> out;
  std::istringstream in(*text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    const size_t comma = line.find(',');
    if (comma == std::string::npos) {
      throw std::invalid_argument(path + ":" + std::to_string(n) + ": expected 'task,instruction'");
    }
    const std::string task = Trim(line.substr(0, comma));
    std::string ins = Trim(line.substr(comma + 1));
    if (task == "task" && ins == "instruction") continue;
    if (ins.size() >= 2 && ins.front() == '"' && ins.back() == '"') ins = ins.substr(1, ins.size() - 2);
    int cls;
    try {
      cls = static_cast<int>(lift::world::ParseSetup(task));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(path + ":" + std::to_string(n) + ": " + e.what());
    }
    out.emplace_back(cls, ins);
  }
  return out;
}

ReportResult WriteVlmReport(const config::RewardConfig& cfg, const ReportOptions& o) {
  torch::NoGradGuard no_grad;
  auto log = Log("vlm");
  ExpectedModel expected{cfg.architecture(), static_cast<int>(cfg.window())};
  auto model = LoadTinyClip(o.model_path, &expected);
  const int h = model->window();
  MakeDirs(o.out_dir);
  std::vector<std::pair<int, std::string>> custom;
  if (!o.instructions_csv.empty()) custom = ReadInstructionsCsv(o.instructions_csv);

  // Held-out data: world seeds the training never sees.
  const auto all_eval = lift::world::EvaluationWorldSeeds(64, kReportSeedRng);
  DataOptions d;
  d.world_seeds.assign(all_eval.begin(), all_eval.begin() + std::min<size_t>(all_eval.size(), o.world_seeds));
  d.demo_episodes = o.episodes_per_seed;
  d.near_miss_episodes = 1;
  d.play_episodes = 1;
  d.cross_task_episodes = 1;
  d.max_steps = static_cast<int>(cfg.training().max_episode_steps());
  d.threads = static_cast<int>(cfg.training().data_threads());
  d.height = model->frame_height();
  d.width = model->frame_width();
  d.window = h;
  d.seed = cfg.training().seed() + 1000;
  log->info("report: generating held-out episodes (8 setups x {} world seeds)", d.world_seeds.size());
  ClipDataset data = BuildClipDataset(d);

  // Video embedding of every window of every episode, frame-once: an
  // episode is one segment with frame 0 replicated H-1 times in front.
  std::vector<torch::Tensor> episode_video(data.episodes.size());
  const size_t fb = data.FrameBytes();
  for (size_t i = 0; i < data.episodes.size(); ++i) {
    const EpisodeData& e = data.episodes[i];
    std::vector<uint8_t> padded;
    padded.reserve((e.num_frames + h - 1) * fb);
    for (int k = 0; k < h - 1; ++k) padded.insert(padded.end(), e.Frame(0), e.Frame(0) + fb);
    padded.insert(padded.end(), e.frames.begin(), e.frames.end());
    episode_video[i] = EncodeSegmentWindows(*model, {{padded.data(), e.num_frames, e.height, e.width}});
  }
  auto clip_video = [&](const Clip& c) { return episode_video[c.episode][c.end_frame]; };
  const double scale = model->LogitScale();
  std::vector<std::string> human;
  for (Setup s : lift::world::AllSetups()) human.push_back(lift::world::HumanInstruction(s));
  const torch::Tensor human_text = model->EncodeText(human);  // [8, D]

  // Scores of every clip against the 8 human instructions.
  std::vector<torch::Tensor> rows;
  for (const Clip& c : data.clips) rows.push_back(clip_video(c));
  const torch::Tensor video = torch::stack(rows);                     // [N, D]
  const torch::Tensor scores = video.matmul(human_text.t()) * scale;  // [N, 8]
  auto sc = scores.accessor<float, 2>();

  ReportResult r;
  std::vector<double> all_neg, all_pos;
  std::ostringstream auc_table;
  auc_table << "| task | instruction | success clips | hard negatives | ROC-AUC | median score success | median score "
               "negatives |\n|---|---|---|---|---|---|---|\n";
  for (int c = 0; c < lift::world::kNumSetups; ++c) {
    std::vector<double> pos, neg;
    for (size_t i = 0; i < data.clips.size(); ++i) {
      const Clip& clip = data.clips[i];
      const EpisodeData& e = data.episodes[clip.episode];
      if (clip.label == c) {
        pos.push_back(sc[i][c]);
      } else if (static_cast<int>(e.setup) == c) {
        neg.push_back(sc[i][c]);  // same scene: approach, near miss, play, other task
      }
    }
    const double auc = RocAuc(pos, neg);
    r.auc.push_back(auc);
    all_neg.insert(all_neg.end(), neg.begin(), neg.end());
    all_pos.insert(all_pos.end(), pos.begin(), pos.end());
    auc_table << "| " << lift::world::SetupNames()[c] << " | " << human[c] << " | " << pos.size() << " | " << neg.size()
              << " | " << F(auc) << " | " << F(Quantile(pos, 0.5), 1) << " | " << F(Quantile(neg, 0.5), 1) << " |\n";
  }
  double sum = 0;
  int n = 0;
  for (double a : r.auc) {
    if (!std::isnan(a)) {
      sum += a;
      ++n;
    }
  }
  r.mean_auc = n ? sum / n : std::nan("");
  r.recommended_b = Quantile(all_neg, 0.95);
  r.positive_median = Quantile(all_pos, 0.5);
  r.negative_median = Quantile(all_neg, 0.5);

  // R@1 among the 8 instructions (class-balanced over the tasks' success clips).
  auto recall_at_1 = [&](const torch::Tensor& text, std::vector<double>* per_class) {
    const torch::Tensor s = video.matmul(text.t());
    const torch::Tensor best = s.argmax(1);
    auto b = best.accessor<int64_t, 1>();
    std::vector<int> hit(lift::world::kNumSetups, 0), tot(lift::world::kNumSetups, 0);
    for (size_t i = 0; i < data.clips.size(); ++i) {
      const int c = data.clips[i].label;
      if (c < 0 || c >= lift::world::kNumSetups) continue;
      ++tot[c];
      hit[c] += b[i] == c;
    }
    double acc = 0;
    int k = 0;
    per_class->clear();
    for (int c = 0; c < lift::world::kNumSetups; ++c) {
      per_class->push_back(tot[c] ? static_cast<double>(hit[c]) / tot[c] : std::nan(""));
      if (tot[c]) {
        acc += static_cast<double>(hit[c]) / tot[c];
        ++k;
      }
    }
    return k ? acc / k : std::nan("");
  };
  std::vector<double> r1_class;
  r.r1 = recall_at_1(human_text, &r1_class);
  // Held-out paraphrases: variant k uses the k-th paraphrase of every task.
  std::vector<double> para_r1s;
  std::vector<double> para_class_sum(lift::world::kNumSetups, 0);
  const size_t variants = HeldOutParaphrases(0).size();
  std::vector<double> para_auc_sum(lift::world::kNumSetups, 0);
  for (size_t k = 0; k < variants; ++k) {
    std::vector<std::string> texts;
    for (int c = 0; c < lift::world::kNumSetups; ++c)
      texts.push_back(HeldOutParaphrases(c)[k % HeldOutParaphrases(c).size()]);
    std::vector<double> pc;
    para_r1s.push_back(recall_at_1(model->EncodeText(texts), &pc));
    for (int c = 0; c < lift::world::kNumSetups; ++c) para_class_sum[c] += pc[c];
  }
  r.r1_paraphrase = 0;
  for (double v : para_r1s) r.r1_paraphrase += v / static_cast<double>(para_r1s.size());

  // Custom instructions: AUC of each wording for its task, and R@1 when it
  // replaces the human instruction of its task.
  std::ostringstream custom_table;
  if (!custom.empty()) {
    custom_table << "| task | instruction | ROC-AUC | R@1 (replacing the human instruction) |\n|---|---|---|---|\n";
    for (const auto& [c, ins] : custom) {
      const torch::Tensor t = model->EncodeText({ins});
      const torch::Tensor s = (video.matmul(t[0]) * scale).contiguous();
      auto sa = s.accessor<float, 1>();
      std::vector<double> pos, neg;
      for (size_t i = 0; i < data.clips.size(); ++i) {
        const Clip& clip = data.clips[i];
        if (clip.label == c)
          pos.push_back(sa[i]);
        else if (static_cast<int>(data.episodes[clip.episode].setup) == c)
          neg.push_back(sa[i]);
      }
      torch::Tensor texts = human_text.clone();
      texts[c] = t[0];
      std::vector<double> pc;
      recall_at_1(texts, &pc);
      custom_table << "| " << lift::world::SetupNames()[c] << " | " << ins << " | " << F(RocAuc(pos, neg)) << " | "
                   << F(pc[c]) << " |\n";
    }
  }

  // Reward over one demo episode per task, raw and stabilized (the paper's
  // "VLM reward examples" figure). Step t's window ends at s_{t+1} = frame t+1.
  StabilizationOptions so;
  so.a = cfg.stabilization().a();
  so.b = cfg.stabilization().b();
  so.window = static_cast<int>(cfg.stabilization().window());
  so.enabled = true;
  std::ostringstream plot;
  plot << "set terminal pngcairo size 1600,700 font ',9'\n"
       << "set output '" << o.out_dir << "/reward_examples.png'\n"
       << "set multiplot layout 2,4 title 'lift-vlm: raw reward (exp(s)*cos, left) and stabilized reward (a=" << so.a
       << ", b=" << so.b << ", W=" << so.window << ", right) over one held-out demo episode'\n"
       << "set xlabel 'step'\nset ytics nomirror\nset y2tics\nset key top left\n";
  for (int c = 0; c < lift::world::kNumSetups; ++c) {
    int ep = -1;
    for (size_t i = 0; i < data.episodes.size(); ++i) {
      const auto& e = data.episodes[i];
      if (static_cast<int>(e.setup) == c && e.task == e.setup && e.kind == lift::world::AgentKind::kDemo && e.success) {
        ep = static_cast<int>(i);
        break;
      }
    }
    const std::string dat = o.out_dir + "/reward_" + lift::world::SetupNames()[c] + ".dat";
    std::ostringstream rows_out;
    int success_step = -1;
    if (ep >= 0) {
      const auto& e = data.episodes[ep];
      success_step = e.first_success_step;
      const torch::Tensor raw = (episode_video[ep].matmul(human_text[c]) * scale).contiguous();
      std::vector<float> raw_steps;
      for (int t = 0; t + 1 < e.num_frames; ++t) raw_steps.push_back(raw[t + 1].item<float>());
      const std::vector<float> stab = StabilizeEpisode(raw_steps, so);
      rows_out << "# step raw stabilized\n";
      for (size_t t = 0; t < raw_steps.size(); ++t) rows_out << t << " " << raw_steps[t] << " " << stab[t] << "\n";
    }
    WriteFileAtomic(dat, rows_out.str().empty() ? "# no successful demo\n0 0 0\n" : rows_out.str());
    plot << "set title '" << human[c] << (ep < 0 ? " (no successful demo)" : "") << "'\n";
    if (success_step >= 0) {
      plot << "set arrow 1 from " << success_step << ", graph 0 to " << success_step
           << ", graph 1 nohead dt 2 lc rgb 'gray'\n";
    } else {
      plot << "unset arrow 1\n";
    }
    plot << "plot '" << dat
         << "' using 1:2 with lines lw 2 title 'raw' axes x1y1, '' using 1:3 with steps lw 2 title 'stabilized' axes "
            "x1y2\n";
  }
  plot << "unset multiplot\n";
  const std::string gp = o.out_dir + "/reward_examples.gp";
  WriteFileAtomic(gp, plot.str());
  const int rc = std::system(("gnuplot '" + gp + "' > '" + o.out_dir + "/gnuplot.log' 2>&1").c_str());
  const bool plotted = rc == 0;
  if (!plotted) log->warn("gnuplot failed (rc {}); see {}/gnuplot.log", rc, o.out_dir);

  // Markdown.
  std::ostringstream md;
  md << "# Video-text reward model report\n\n"
     << "- model: `" << o.model_path << "` (" << model->name() << ", hash " << HashHex(model->content_hash())
     << ", H=" << h << ", D=" << model->embed_dim() << ", exp(logit_scale)=" << F(scale, 2) << ")\n"
     << "- held-out data: 8 setups x " << d.world_seeds.size() << " evaluation world seeds (none in training), "
     << data.episodes.size() << " episodes (" << d.demo_episodes
     << " demo, 1 near-miss, 1 play, 1 other-task demo per setup and seed), " << data.clips.size()
     << " labelled clips\n"
     << "- raw score = exp(logit_scale) * cos(video of the H frames ending at s_{t+1}, instruction)\n\n"
     << "## Summary\n\n"
     << "| metric | value | target |\n|---|---|---|\n"
     << "| mean per-task ROC-AUC (success vs hard negatives) | " << F(r.mean_auc) << " | >= 0.90 |\n"
     << "| R@1 among the 8 human instructions | " << F(r.r1) << " | >= 0.9 |\n"
     << "| R@1 with held-out paraphrases (mean of " << variants << " sets) | " << F(r.r1_paraphrase) << " | |\n\n"
     << "## Per task\n\n"
     << auc_table.str() << "\n"
     << "Hard negatives of a task are every other labelled clip of its own setup: the demonstrator's approach "
     << "before the event, near-miss clips (hits that do not kill, approaches without use), play, and another "
     << "task's demonstration in the same scene.\n\n"
     << "| task | R@1 (human) | R@1 (held-out paraphrases) |\n|---|---|---|\n";
  for (int c = 0; c < lift::world::kNumSetups; ++c) {
    md << "| " << lift::world::SetupNames()[c] << " | " << F(r1_class[c]) << " | "
       << F(para_class_sum[c] / static_cast<double>(variants)) << " |\n";
  }
  md << "\nHeld-out paraphrases:\n\n";
  for (int c = 0; c < lift::world::kNumSetups; ++c) {
    md << "- " << lift::world::SetupNames()[c] << ": ";
    for (size_t k = 0; k < HeldOutParaphrases(c).size(); ++k)
      md << (k ? ", " : "") << "\"" << HeldOutParaphrases(c)[k] << "\"";
    md << "\n";
  }
  if (!custom.empty()) md << "\n## Instructions from " << o.instructions_csv << "\n\n" << custom_table.str();
  md << "\n## Calibration of the stabilization offset b\n\n"
     << "Raw scores of the hard negatives (all tasks, each with its own instruction): median "
     << F(r.negative_median, 2) << ", 95th percentile **" << F(r.recommended_b, 2) << "**; success clips: median "
     << F(r.positive_median, 2) << ".\n"
     << "b = the 95th percentile of the negatives: the trailing mean only pays once the window looks like "
        "success. Configured: b = "
     << so.b << " (reward.stabilization.b).\n\n"
     << "## Reward over a demo episode\n\n"
     << (plotted ? "![reward examples](reward_examples.png)\n" : "(gnuplot failed: see gnuplot.log)\n")
     << "\nDashed line: the step after which the task's success check first fired.\n";
  r.report_path = o.out_dir + "/report.md";
  WriteFileAtomic(r.report_path, md.str());
  log->info("report: mean ROC-AUC {:.3f}, R@1 {:.3f}, R@1 paraphrased {:.3f}, recommended b {:.2f} -> {}", r.mean_auc,
            r.r1, r.r1_paraphrase, r.recommended_b, r.report_path);
  return r;
}

}  // namespace lift::reward
