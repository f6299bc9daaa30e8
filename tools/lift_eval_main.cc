// lift-eval: zero-shot evaluation of a policy on the paper's 8 target tasks.
//
//   lift-eval --config FILE --checkpoint PATH [--episodes 20] [--record N] [--out DIR]
//   lift-eval --config FILE --checkpoints S1_260,S1_280,S1_300 --checkpoints S2_260,... (one
//             flag per training seed; its checkpoints are averaged, seeds give mean ± SE)
//   lift-eval --config FILE --policy prior --checkpoint PRIOR.blob
//   lift-eval --config FILE --policy scripted|noop          (sanity rows)
//   lift-eval compose --base FILE --method FILE [--set a=b] --out FILE
//   lift-eval compare --baseline DIR --candidate DIR   (trained vs prior, with SEs)
//   lift-eval --config FILE calibrate --prior PRIOR.blob [--out DIR]   (reward W, b, a)
// See docs/evaluation.md.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <torch/torch.h>

#include "lift/apt/intrinsic_reward.h"
#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/files.h"
#include "lift/common/logging.h"
#include "lift/eval/calibrate.h"
#include "lift/eval/config.h"
#include "lift/eval/evaluator.h"
#include "lift/eval/net_policy.h"
#include "lift/eval/report.h"
#include "lift/eval/tasks.h"
#include "run_config.pb.h"

namespace {

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

int Compose(const std::string& base, const std::string& method, const std::vector<std::string>& sets,
            const std::string& out) {
  auto cfg = lift::eval::ComposeConfig(base, method, sets);
  // Check the parts this component owns before anyone launches with it.
  auto text = lift::eval::ComposedConfigText(cfg, base, method, sets);
  lift::config::RunConfig check;
  auto source = lift::ParseTextConfig(out.empty() ? "<composed>" : out, text, {}, &check);
  lift::ValidateRunConfigCommon(check, source);
  lift::eval::ValidateEvalConfig(check, &source);
  lift::apt::ValidateAptConfig(check, &source);
  if (out.empty() || out == "-") {
    std::cout << text;
  } else {
    const auto parent = std::filesystem::path(out).parent_path();
    if (!parent.empty()) lift::MakeDirs(parent.string());
    lift::WriteFileAtomic(out, text);
  }
  return lift::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("eval", [&]() -> int {
    CLI::App app{"lift-eval: zero-shot evaluation on the 8 target tasks (docs/evaluation.md)"};
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    std::string policy_kind, checkpoint, instructions, out_dir, method, tasks_flag;
    std::vector<std::string> checkpoint_groups;
    int episodes = -1, record = -1, envs = -1, threads = -1;
    bool argmax = false;
    app.add_option("--policy", policy_kind, "checkpoint (default with --checkpoint[s]) | prior | scripted | noop")
        ->check(CLI::IsMember({"checkpoint", "prior", "scripted", "noop"}));
    app.add_option("--checkpoint", checkpoint, "policy blob, learner checkpoint dir (iter_N) or checkpoint root");
    app.add_option("--checkpoints", checkpoint_groups,
                   "comma-separated checkpoints of one training seed, averaged (repeat per seed)");
    app.add_option("--episodes", episodes, "rollouts per task (default eval.episodes = 20)");
    app.add_option("--instructions", instructions, "CSV task,instruction replacing the human instructions");
    app.add_option("--record", record, "GIFs of the first N episodes per task");
    app.add_option("--out", out_dir, "output directory (default eval.out_dir or <run_dir>/eval)");
    app.add_option("--method", method, "method label in the report (default: run_id)");
    app.add_option("--tasks", tasks_flag, "comma-separated setup names (default: all 8)");
    app.add_option("--envs", envs, "environments per batched forward (eval.parallel_envs)");
    app.add_option("--threads", threads, "evaluation threads (eval.threads)");
    app.add_flag("--argmax", argmax, "per-head argmax instead of the paper's sampling");
    std::string c_base, c_method, c_out;
    std::vector<std::string> c_sets;
    auto* compose = app.add_subcommand("compose", "overlay a method preset on a base run config");
    compose->add_option("--base", c_base, "base run config (deploy/configs/*.textproto)");
    compose->add_option("--method", c_method, "method overlay (deploy/configs/methods/*.textproto)");
    compose->add_option("--set", c_sets, "override after the overlay (repeatable)");
    compose->add_option("--out", c_out, "output file (default: stdout)");
    lift::eval::CalibrationRunOptions cal;
    auto* calibrate = app.add_subcommand(
        "calibrate",
        "pick the stabilization W, b, a from whole scored episodes (prior rollouts, demos, near-misses, "
        "play) and report reward recall/precision per task");
    calibrate->add_option("--prior", cal.prior_path, "behaviour prior blob (lift-prior train)")->required();
    calibrate->add_option("--prior-episodes", cal.prior_episodes_per_setup, "prior rollouts per setup")
        ->capture_default_str();
    calibrate
        ->add_option("--scripted-episodes", cal.scripted_episodes_per_setup,
                     "demo, near-miss and play episodes per setup (each)")
        ->capture_default_str();
    calibrate
        ->add_option("--disagreements", cal.disagreements_per_task,
                     "per task, write GIFs and frame sheets of up to N prior rollouts where reward and "
                     "success disagree (<out>/disagreements/)")
        ->capture_default_str();
    calibrate->add_flag("--write-scores", cal.write_scores,
                        "also write <out>/scores.csv: every step's logit score against every setup's "
                        "instruction");
    calibrate->add_option("--calibration-seed", cal.seed, "seed of the episodes")->capture_default_str();
    calibrate->add_option("--out", cal.out_dir, "output directory (default <run_dir>/calibration)");
    std::string cmp_baseline, cmp_candidate, cmp_baseline_name = "prior", cmp_candidate_name = "trained";
    double cmp_min_rate = 0.35, cmp_min_ratio = 2.0, cmp_within = 0;
    auto* compare =
        app.add_subcommand("compare", "did the candidate beat the baseline? (two lift-eval output directories)");
    compare->add_option("--baseline", cmp_baseline, "lift-eval --out directory of the baseline")->required();
    compare->add_option("--candidate", cmp_candidate, "lift-eval --out directory of the candidate")->required();
    compare->add_option("--baseline-name", cmp_baseline_name)->capture_default_str();
    compare->add_option("--candidate-name", cmp_candidate_name)->capture_default_str();
    compare->add_option("--min-rate", cmp_min_rate, "success the candidate must reach")->capture_default_str();
    compare->add_option("--min-ratio", cmp_min_ratio, "multiple of the baseline it must reach")->capture_default_str();
    compare
        ->add_option("--within", cmp_within,
                     "also say whether the success differs by at most this much (e.g. 0.05 for a rewording)")
        ->check(CLI::NonNegativeNumber);
    LIFT_PARSE_CLI(app, argc, argv);
    lift::InitLogging({"eval", flags.id, flags.log_level, ""});
    if (compose->parsed()) return Compose(c_base, c_method, c_sets, c_out);
    if (compare->parsed()) {
      const auto c = lift::eval::CompareEvaluations(cmp_baseline, cmp_candidate);
      std::cout << lift::eval::FormatComparison(c, cmp_baseline_name, cmp_candidate_name, cmp_min_rate, cmp_min_ratio,
                                                /*sigmas=*/3.0, cmp_within);
      return lift::kExitOk;
    }
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }

    lift::config::RunConfig cfg;
    auto source = lift::LoadRunConfig(flags, &cfg);
    lift::eval::ValidateEvalConfig(cfg, &source);
    lift::SetComputeThreads(static_cast<int>(cfg.torch_threads()));
    const auto& ec = cfg.eval();
    if (calibrate->parsed()) {
      if (cal.out_dir.empty()) cal.out_dir = (std::filesystem::path(cfg.run_dir()) / "calibration").string();
      cal.parallel_envs = envs > 0 ? envs : static_cast<int>(ec.parallel_envs());
      const auto run = lift::eval::RunCalibration(cfg, cal);
      if (auto report = lift::ReadFile(run.report_path); report.ok()) std::cout << *report << std::flush;
      return lift::kExitOk;
    }

    std::vector<std::string> task_names(ec.tasks().begin(), ec.tasks().end());
    if (!tasks_flag.empty()) task_names = SplitComma(tasks_flag);
    auto tasks = lift::eval::DefaultTasks(task_names);
    if (instructions.empty()) instructions = ec.instructions_file();
    if (!instructions.empty()) lift::eval::ApplyInstructionsFile(instructions, &tasks);

    lift::eval::EvalOptions opt;
    opt.episodes = episodes > 0 ? episodes : static_cast<int>(ec.episodes());
    opt.seed = ec.seed();
    opt.parallel_envs = envs > 0 ? envs : static_cast<int>(ec.parallel_envs());
    opt.threads = threads > 0 ? threads : static_cast<int>(ec.threads());
    opt.max_steps = static_cast<int>(ec.max_steps());
    opt.world.height = static_cast<int>(cfg.world().height());
    opt.world.width = static_cast<int>(cfg.world().width());
    opt.world.max_steps = static_cast<int>(cfg.world().max_steps());
    opt.gif_delay_cs = static_cast<int>(ec.gif_delay_cs());
    const int record_n = record >= 0 ? record : static_cast<int>(ec.record());
    if (out_dir.empty()) out_dir = ec.out_dir();
    if (out_dir.empty()) out_dir = (std::filesystem::path(cfg.run_dir()) / "eval").string();
    if (method.empty()) method = cfg.run_id();
    const bool sample = ec.sample() && !argmax;

    if (!checkpoint.empty()) checkpoint_groups.insert(checkpoint_groups.begin(), checkpoint);
    if (policy_kind.empty()) policy_kind = checkpoint_groups.empty() ? "" : "checkpoint";
    if (policy_kind.empty()) {
      throw std::invalid_argument("give --checkpoint/--checkpoints, or --policy prior|scripted|noop");
    }
    if ((policy_kind == "checkpoint" || policy_kind == "prior") && checkpoint_groups.empty()) {
      throw std::invalid_argument("--policy " + policy_kind + " needs --checkpoint PATH");
    }
    if (policy_kind == "scripted" || policy_kind == "noop") checkpoint_groups = {policy_kind};

    lift::eval::InstructionEmbeddings embeddings;
    if (policy_kind == "checkpoint") {
      embeddings = lift::eval::EmbedWithRewardModel(cfg, tasks);
      if (!instructions.empty()) {
        // Before the episodes: does the reward model read each rewording
        // as its own task? (The policy sees only this embedding.)
        const auto paper = lift::eval::EmbedWithRewardModel(cfg, lift::eval::DefaultTasks(task_names));
        for (const auto& m : lift::eval::MatchWordings(embeddings, paper)) {
          if (m.nearest_is_own()) {
            lift::Log()->info("wording {}: cosine {:.3f} to the paper's instruction, nearest to it", m.task,
                              m.own_cosine);
          } else {
            lift::Log()->warn(
                "wording {}: cosine {:.3f} to the paper's instruction but {:.3f} to {}'s: the policy "
                "will likely do that task",
                m.task, m.own_cosine, m.nearest_cosine, m.nearest_task);
          }
        }
      }
    }
    std::vector<lift::eval::SeedRuns> seeds;
    for (size_t g = 0; g < checkpoint_groups.size(); ++g) {
      lift::eval::SeedRuns seed{"seed" + std::to_string(g + 1), {}};
      const auto paths = SplitComma(checkpoint_groups[g]);
      for (size_t c = 0; c < paths.size(); ++c) {
        lift::eval::PolicyFactory factory;
        if (policy_kind == "scripted") {
          factory = lift::eval::ScriptedDemoFactory();
        } else if (policy_kind == "noop") {
          factory = lift::eval::NoopFactory();
        } else {
          auto emb = embeddings;
          if (policy_kind == "prior") {
            // Adapters at g = 0: the instruction cannot change the output.
            auto probe = lift::eval::LoadPolicyCheckpoint(paths[c]);
            emb = lift::eval::ZeroEmbeddings(tasks, probe.net->instruction_dim());
          }
          // One sampling seed for every checkpoint: each episode meets the same
          // random numbers under every checkpoint (and every wording), so
          // their differences are paired comparisons.
          factory = lift::eval::NetPolicyFactory(paths[c], emb, sample, opt.seed,
                                                 /*reset_adapters=*/policy_kind == "prior");
        }
        lift::eval::EvalOptions o = opt;
        // GIFs of the first seed's last checkpoint only (the qualitative figure).
        if (g == 0 && c + 1 == paths.size() && record_n > 0) {
          o.record = record_n;
          o.gif_dir = (std::filesystem::path(out_dir) / "gifs").string();
          o.gif_prefix = method + "_";
        }
        lift::Log()->info("evaluating {} ({}) on {} tasks x {} episodes, {} envs x {} threads, {}", paths[c],
                          seed.seed_label, tasks.size(), o.episodes, o.parallel_envs, o.threads,
                          sample ? "sampled actions" : "argmax actions");
        auto run = lift::eval::Evaluate(factory, tasks, o);
        run.label = paths[c];
        for (const auto& t : run.tasks) {
          lift::Log()->info("  {:<14} {:>3}/{:<3} {:.2f}  (mean length {:.0f})", t.task, t.successes, t.episodes,
                            t.rate(), t.mean_steps);
        }
        lift::Log()->info("  mean success {:.3f}; {} env steps in {:.1f} s", run.mean(), run.env_steps, run.seconds);
        seed.runs.push_back(std::move(run));
      }
      seeds.push_back(std::move(seed));
    }
    auto summary = lift::eval::Summarize(method, seeds);
    lift::eval::WriteReport(out_dir, seeds, summary);
    std::cout << lift::eval::FormatMarkdown(summary) << std::flush;
    lift::Log()->info("report written to {}/summary.md (+ summary.csv, per_task.csv, episodes.csv)", out_dir);
    return lift::kExitOk;
  });
}
