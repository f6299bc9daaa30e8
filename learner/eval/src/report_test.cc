#include "lift/eval/report.h"

#include <unistd.h>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "lift/common/files.h"
#include "lift/eval/tasks.h"

namespace lift::eval {
namespace {

RunResult MakeRun(const std::string& label, std::vector<int> successes, int episodes) {
  RunResult r;
  r.label = label;
  const char* names[] = {"milk_cow", "shear_sheep"};
  for (size_t i = 0; i < successes.size(); ++i) {
    r.tasks.push_back({names[i], "instr " + std::to_string(i), episodes, successes[i], 10.0});
  }
  return r;
}

TEST(ReportTest, MeanSeHandChecked) {
  auto e = MeanSe({0.2, 0.4, 0.6});
  EXPECT_NEAR(e.mean, 0.4, 1e-12);
  EXPECT_NEAR(e.se, 0.2 / std::sqrt(3.0), 1e-12);  // sd 0.2
  EXPECT_EQ(e.n, 3);
  EXPECT_EQ(MeanSe({0.5}).se, 0.0);
}

TEST(ReportTest, AveragesCheckpointsThenSeeds) {
  // Seed 1: checkpoints (milk 10/20, shear 0/20) and (milk 20/20, shear 4/20)
  // -> milk 0.75, shear 0.10, mean 0.425. Seed 2: milk 0.5, shear 0.3 -> 0.4.
  std::vector<SeedRuns> seeds{{"seed1", {MakeRun("a", {10, 0}, 20), MakeRun("b", {20, 4}, 20)}},
                              {"seed2", {MakeRun("c", {10, 6}, 20)}}};
  auto m = Summarize("lift", seeds);
  ASSERT_EQ(m.tasks.size(), 2u);
  EXPECT_NEAR(m.seed_task_rate[0][0], 0.75, 1e-12);
  EXPECT_NEAR(m.seed_task_rate[0][1], 0.10, 1e-12);
  EXPECT_NEAR(m.seed_mean[0], 0.425, 1e-12);
  EXPECT_NEAR(m.seed_mean[1], 0.4, 1e-12);
  EXPECT_NEAR(m.overall.mean, 0.4125, 1e-12);
  EXPECT_NEAR(m.overall.se, std::sqrt(2 * 0.0125 * 0.0125) / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(m.task[0].mean, 0.625, 1e-12);
  EXPECT_EQ(m.checkpoints, 2);
  const std::string md = FormatMarkdown(m);
  EXPECT_NE(md.find("| milk_cow | instr 0 | 0.75 | 0.50 | 0.62 ± 0.12 |"), std::string::npos) << md;
  EXPECT_NE(md.find("**0.41 ± 0.01**"), std::string::npos) << md;
}

TEST(ReportTest, RejectsMismatchedTasks) {
  std::vector<SeedRuns> seeds{{"s1", {MakeRun("a", {1, 2}, 5)}}, {"s2", {MakeRun("b", {1}, 5)}}};
  EXPECT_THROW(Summarize("x", seeds), std::invalid_argument);
  EXPECT_THROW(Summarize("x", {}), std::invalid_argument);
}

TEST(ReportTest, WritesCsvAndMarkdown) {
  const auto dir = std::filesystem::temp_directory_path() / ("lift_eval_report_" + std::to_string(::getpid()));
  std::vector<SeedRuns> seeds{{"seed1", {MakeRun("ck,1", {3, 1}, 4)}}};
  seeds[0].runs[0].episodes.push_back({0, 0, 123, 9, true, false, 17, ""});
  auto m = Summarize("apt", seeds);
  WriteReport(dir.string(), seeds, m);
  auto summary = lift::ReadFile((dir / "summary.csv").string());
  ASSERT_TRUE(summary.ok());
  EXPECT_NE(summary->find("apt,milk_cow,0.7500,0.0000,1"), std::string::npos) << *summary;
  EXPECT_NE(summary->find("apt,mean,0.5000,0.0000,1"), std::string::npos) << *summary;
  auto episodes = lift::ReadFile((dir / "episodes.csv").string());
  ASSERT_TRUE(episodes.ok());
  EXPECT_NE(episodes->find("apt,seed1,\"ck,1\",milk_cow,0,123,1,0,17,"), std::string::npos) << *episodes;
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.md"));
  EXPECT_TRUE(std::filesystem::exists(dir / "per_task.csv"));
  std::filesystem::remove_all(dir);
}

// Writes an evaluation with `successes[t]` of `episodes` successes per task:
// episodes first..first+successes[t]-1 succeed.
std::string WriteEvaluation(const std::string& name, std::vector<int> successes, int episodes, int first = 0) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("lift_eval_compare_" + name + "_" + std::to_string(::getpid()));
  RunResult run = MakeRun("ck,1", successes, episodes);
  for (size_t t = 0; t < successes.size(); ++t) {
    for (int e = 0; e < episodes; ++e) {
      run.episodes.push_back({int(t), e, 100u + uint32_t(e), 7, e >= first && e < first + successes[t], false, 50, ""});
    }
  }
  std::vector<SeedRuns> seeds{{"seed1", {run}}};
  WriteReport(dir.string(), seeds, Summarize(name, seeds));
  return dir.string();
}

TEST(ReportTest, ComparisonGivesRatesBinomialErrorsAndAPlainVerdict) {
  // Prior 4/40 (0.10), trained 18/40 (0.45): ratio 4.5, difference 0.35
  // with SE sqrt(0.1*0.9/40 + 0.45*0.55/40) = 0.0919 -> 3.8 SE.
  const std::string prior = WriteEvaluation("prior", {2, 2}, 20);
  const std::string trained = WriteEvaluation("trained", {14, 4}, 20);
  const Comparison c = CompareEvaluations(prior, trained);
  ASSERT_EQ(c.tasks.size(), 2u);
  EXPECT_DOUBLE_EQ(c.baseline, 0.10);
  EXPECT_DOUBLE_EQ(c.candidate, 0.45);
  EXPECT_DOUBLE_EQ(c.candidate_task[0], 0.70);
  EXPECT_EQ(c.candidate_episodes, 40);
  EXPECT_NEAR(c.difference_se, std::sqrt(0.1 * 0.9 / 40 + 0.45 * 0.55 / 40), 1e-12);
  EXPECT_NEAR(c.ratio(), 4.5, 1e-12);
  const std::string text = FormatComparison(c, "prior", "trained");
  EXPECT_NE(text.find("at least 0.35: yes"), std::string::npos) << text;
  EXPECT_NE(text.find("(ratio 4.50): yes"), std::string::npos) << text;
  EXPECT_NE(text.find("= 3.8 standard errors"), std::string::npos) << text;
  EXPECT_NE(text.find("more than 3: yes"), std::string::npos) << text;
  // The same policy against itself passes nothing.
  const std::string same = FormatComparison(CompareEvaluations(prior, prior), "prior", "prior");
  EXPECT_NE(same.find("at least 0.35: NO"), std::string::npos) << same;
  EXPECT_NE(same.find("more than 3: NO"), std::string::npos) << same;
  EXPECT_THROW(CompareEvaluations(prior, prior + "_missing"), std::runtime_error);
  std::filesystem::remove_all(prior);
  std::filesystem::remove_all(trained);
}

// The same episodes on both sides are compared in pairs: 14 of 40 succeed
// for the trained policy only, none for the prior only, so d has mean 0.35
// and SE sqrt((14 - 40 * 0.35^2) / (40 * 39)).
TEST(ReportTest, PairedEpisodesGiveThePairedDifferenceAndAWordingVerdict) {
  const std::string prior = WriteEvaluation("paired_prior", {2, 2}, 20);
  const std::string trained = WriteEvaluation("paired_trained", {14, 4}, 20);
  const Comparison c = CompareEvaluations(prior, trained);
  EXPECT_EQ(c.paired_episodes, 40);
  EXPECT_EQ(c.candidate_only, 14);
  EXPECT_EQ(c.baseline_only, 0);
  EXPECT_DOUBLE_EQ(c.paired_difference, 0.35);
  EXPECT_NEAR(c.paired_se, std::sqrt((14 - 40 * 0.35 * 0.35) / (40.0 * 39)), 1e-12);
  EXPECT_NE(FormatComparison(c, "prior", "trained").find("paired over the same 40 episodes"), std::string::npos);
  // A rewording that succeeds in other episodes, as often overall (7 and 3
  // of 20, shifted by 5): the rates agree, the pairs do not.
  const std::string paper = WriteEvaluation("paired_paper", {7, 3}, 20);
  const std::string reworded = WriteEvaluation("paired_reworded", {7, 3}, 20, /*first=*/5);
  const Comparison w = CompareEvaluations(paper, reworded);
  EXPECT_EQ(w.candidate_only, 5 + 3);
  EXPECT_EQ(w.baseline_only, 5 + 3);
  EXPECT_DOUBLE_EQ(w.paired_difference, 0.0);
  const std::string text = FormatComparison(w, "paper", "reworded", 0.35, 2.0, 3.0, /*within=*/0.05);
  EXPECT_NE(text.find("within 0.05 of the paper: yes (difference 0.000"), std::string::npos) << text;
  EXPECT_NE(text.find(", paired)"), std::string::npos) << text;
  const std::string worse = WriteEvaluation("paired_worse", {3, 3}, 20);
  const std::string far = FormatComparison(CompareEvaluations(paper, worse), "paper", "reworded", 0.35, 2.0, 3.0, 0.05);
  EXPECT_NE(far.find("within 0.05 of the paper: NO (difference -0.100"), std::string::npos) << far;
  // Without --within there is no wording line.
  EXPECT_EQ(FormatComparison(w, "paper", "reworded").find("within"), std::string::npos);
  for (const auto& d : {prior, trained, paper, reworded, worse}) std::filesystem::remove_all(d);
}

TEST(TasksTest, DefaultTasksUseThePapersInstructions) {
  auto t = DefaultTasks();
  ASSERT_EQ(t.size(), 8u);
  EXPECT_EQ(t[0].name, "milk_cow");
  EXPECT_EQ(t[0].instruction, lift::world::HumanInstruction(lift::world::Setup::kMilkCow));
  EXPECT_THROW(DefaultTasks({"bake_cake"}), std::invalid_argument);
}

TEST(TasksTest, ParsesInstructionsCsv) {
  auto m = ParseInstructionsCsv(
      "# comment\ntask,instruction\nmilk_cow, fill a bucket with milk \n"
      "shear_sheep,\"get wool, with shears\"\n\n",
      "f.csv");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m["milk_cow"], "fill a bucket with milk");
  EXPECT_EQ(m["shear_sheep"], "get wool, with shears");
  try {
    ParseInstructionsCsv("milk_cow,a\nbake_cake,b\n", "f.csv");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("f.csv:2:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseInstructionsCsv("milk_cow,a\nmilk_cow,b\n", "f"), std::invalid_argument);
  EXPECT_THROW(ParseInstructionsCsv("milk_cow,\n", "f"), std::invalid_argument);
  EXPECT_THROW(ParseInstructionsCsv("milk_cow\n", "f"), std::invalid_argument);
}

}  // namespace
}  // namespace lift::eval
