#include "lift/eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "lift/common/files.h"

namespace lift::eval {
namespace {

std::string Fmt(double v, int decimals = 4) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

Estimate MeanSe(const std::vector<double>& values) {
  Estimate e;
  e.n = static_cast<int>(values.size());
  if (e.n == 0) return e;
  double s = 0;
  for (double v : values) s += v;
  e.mean = s / e.n;
  if (e.n >= 2) {
    double ss = 0;
    for (double v : values) ss += (v - e.mean) * (v - e.mean);
    e.se = std::sqrt(ss / (e.n - 1)) / std::sqrt(static_cast<double>(e.n));
  }
  return e;
}

MethodSummary Summarize(const std::string& method, const std::vector<SeedRuns>& seeds) {
  if (seeds.empty()) throw std::invalid_argument("eval: nothing to summarize");
  MethodSummary m;
  m.method = method;
  for (const auto& seed : seeds) {
    if (seed.runs.empty()) throw std::invalid_argument("eval: seed " + seed.seed_label + " has no runs");
    for (const auto& run : seed.runs) {
      if (m.tasks.empty()) {
        for (const auto& t : run.tasks) {
          m.tasks.push_back(t.task);
          m.instructions.push_back(t.instruction);
        }
        m.episodes = run.tasks.empty() ? 0 : run.tasks[0].episodes;
      }
      if (run.tasks.size() != m.tasks.size()) throw std::invalid_argument("eval: runs have different task lists");
      for (size_t i = 0; i < m.tasks.size(); ++i) {
        if (run.tasks[i].task != m.tasks[i]) throw std::invalid_argument("eval: runs have different task lists");
      }
    }
    std::vector<double> rate(m.tasks.size(), 0.0);
    for (const auto& run : seed.runs) {
      for (size_t i = 0; i < rate.size(); ++i) rate[i] += run.tasks[i].rate() / seed.runs.size();
    }
    double mean = 0;
    for (double r : rate) mean += r / rate.size();
    m.seed_task_rate.push_back(rate);
    m.seed_mean.push_back(mean);
    m.checkpoints = std::max<int>(m.checkpoints, static_cast<int>(seed.runs.size()));
  }
  for (size_t i = 0; i < m.tasks.size(); ++i) {
    std::vector<double> v;
    for (const auto& r : m.seed_task_rate) v.push_back(r[i]);
    m.task.push_back(MeanSe(v));
  }
  m.overall = MeanSe(m.seed_mean);
  return m;
}

std::string FormatEstimate(const Estimate& e) {
  if (e.n < 2) return Fmt(e.mean, 2);
  return Fmt(e.mean, 2) + " ± " + Fmt(e.se, 2);
}

std::string FormatMarkdown(const MethodSummary& m) {
  std::ostringstream o;
  o << "### " << m.method << "\n\n";
  o << m.seed_mean.size() << " training seed(s), " << m.checkpoints << " checkpoint(s) per seed, " << m.episodes
    << " episodes per task and checkpoint.\n\n";
  o << "| task | instruction |";
  for (size_t s = 0; s < m.seed_mean.size(); ++s) o << " seed " << s + 1 << " |";
  o << " mean ± SE |\n|---|---|";
  for (size_t s = 0; s < m.seed_mean.size(); ++s) o << "---|";
  o << "---|\n";
  for (size_t i = 0; i < m.tasks.size(); ++i) {
    o << "| " << m.tasks[i] << " | " << m.instructions[i] << " |";
    for (const auto& r : m.seed_task_rate) o << " " << Fmt(r[i], 2) << " |";
    o << " " << FormatEstimate(m.task[i]) << " |\n";
  }
  o << "| **mean** | |";
  for (double v : m.seed_mean) o << " " << Fmt(v, 2) << " |";
  o << " **" << FormatEstimate(m.overall) << "** |\n";
  return o.str();
}

void WriteReport(const std::string& dir, const std::vector<SeedRuns>& seeds, const MethodSummary& m) {
  lift::MakeDirs(dir);
  std::ostringstream ep, per, sum;
  ep << "method,seed,checkpoint,task,episode,world_seed,success,terminal,steps,gif\n";
  per << "method,seed,checkpoint,task,instruction,episodes,successes,rate,mean_steps\n";
  for (const auto& seed : seeds) {
    for (const auto& run : seed.runs) {
      for (const auto& e : run.episodes) {
        ep << CsvField(m.method) << "," << CsvField(seed.seed_label) << "," << CsvField(run.label) << ","
           << run.tasks[e.task].task << "," << e.episode << "," << e.world_seed << "," << (e.success ? 1 : 0) << ","
           << (e.terminal ? 1 : 0) << "," << e.steps << "," << CsvField(e.gif) << "\n";
      }
      for (const auto& t : run.tasks) {
        per << CsvField(m.method) << "," << CsvField(seed.seed_label) << "," << CsvField(run.label) << "," << t.task
            << "," << CsvField(t.instruction) << "," << t.episodes << "," << t.successes << "," << Fmt(t.rate()) << ","
            << Fmt(t.mean_steps, 1) << "\n";
      }
    }
  }
  sum << "method,task,mean,se,seeds\n";
  for (size_t i = 0; i < m.tasks.size(); ++i) {
    sum << CsvField(m.method) << "," << m.tasks[i] << "," << Fmt(m.task[i].mean) << "," << Fmt(m.task[i].se) << ","
        << m.task[i].n << "\n";
  }
  sum << CsvField(m.method) << ",mean," << Fmt(m.overall.mean) << "," << Fmt(m.overall.se) << "," << m.overall.n
      << "\n";
  const std::filesystem::path d(dir);
  lift::WriteFileAtomic((d / "episodes.csv").string(), ep.str());
  lift::WriteFileAtomic((d / "per_task.csv").string(), per.str());
  lift::WriteFileAtomic((d / "summary.csv").string(), sum.str());
  lift::WriteFileAtomic((d / "summary.md").string(), FormatMarkdown(m));
}

namespace {

struct EpisodeCounts {
  std::vector<std::string> tasks;                       // first-seen order
  std::map<std::string, std::pair<int, int>> per_task;  // successes, episodes
  int successes = 0, episodes = 0;
  // "task/episode/world_seed/n" -> success, n counting earlier rows with the
  // same episode (several checkpoints in one directory): the key pairs an
  // episode with the same episode of another evaluation.
  std::map<std::string, bool> outcome;
};

EpisodeCounts ReadEpisodeCounts(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "episodes.csv").string();
  auto text = lift::ReadFile(path);
  if (!text.ok()) throw std::runtime_error("compare: cannot read " + path + ": " + text.status().ToString());
  std::istringstream in(*text);
  std::string line;
  EpisodeCounts c;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n == 1 || line.empty()) continue;  // header
    // method,seed,checkpoint,task,episode,world_seed,success,... (fields
    // before `task` may be quoted; count commas outside quotes).
    std::vector<std::string> fields;
    std::string cur;
    bool quoted = false;
    for (char ch : line) {
      if (ch == '"')
        quoted = !quoted;
      else if (ch == ',' && !quoted) {
        fields.push_back(cur);
        cur.clear();
      } else {
        cur += ch;
      }
    }
    fields.push_back(cur);
    if (fields.size() < 7 || (fields[6] != "0" && fields[6] != "1")) {
      throw std::runtime_error("compare: " + path + ":" + std::to_string(n) + ": malformed episode row");
    }
    const std::string& task = fields[3];
    const std::string episode_key = task + "/" + fields[4] + "/" + fields[5];
    for (int occurrence = 0;; ++occurrence) {
      const std::string key = episode_key + "/" + std::to_string(occurrence);
      if (c.outcome.count(key)) continue;
      c.outcome[key] = fields[6] == "1";
      break;
    }
    if (!c.per_task.count(task)) c.tasks.push_back(task);
    auto& t = c.per_task[task];
    const int success = fields[6] == "1";
    t.first += success;
    t.second += 1;
    c.successes += success;
    c.episodes += 1;
  }
  if (c.episodes == 0) throw std::runtime_error("compare: no episodes in " + path);
  return c;
}

double BinomialSe(double p, int n) { return n > 0 ? std::sqrt(std::max(0.0, p * (1 - p)) / n) : 0.0; }

}  // namespace

double Comparison::ratio() const {
  return baseline > 0 ? candidate / baseline : std::numeric_limits<double>::infinity();
}

Comparison CompareEvaluations(const std::string& baseline_dir, const std::string& candidate_dir) {
  const EpisodeCounts b = ReadEpisodeCounts(baseline_dir);
  const EpisodeCounts c = ReadEpisodeCounts(candidate_dir);
  Comparison out;
  out.tasks = b.tasks;
  for (const auto& t : b.tasks) {
    auto it = c.per_task.find(t);
    if (it == c.per_task.end()) throw std::runtime_error("compare: task " + t + " missing in " + candidate_dir);
    const auto& bt = b.per_task.at(t);
    out.baseline_task.push_back(double(bt.first) / bt.second);
    out.candidate_task.push_back(double(it->second.first) / it->second.second);
  }
  out.baseline_episodes = b.episodes;
  out.candidate_episodes = c.episodes;
  out.baseline = double(b.successes) / b.episodes;
  out.candidate = double(c.successes) / c.episodes;
  out.baseline_se = BinomialSe(out.baseline, b.episodes);
  out.candidate_se = BinomialSe(out.candidate, c.episodes);
  out.difference_se = std::sqrt(out.baseline_se * out.baseline_se + out.candidate_se * out.candidate_se);
  // Episode by episode where both hold the same episode: d = candidate -
  // baseline in {-1, 0, 1}, its mean and standard error.
  double sum = 0, sum_sq = 0;
  for (const auto& [key, base_success] : b.outcome) {
    auto it = c.outcome.find(key);
    if (it == c.outcome.end()) continue;
    const int d = int(it->second) - int(base_success);
    ++out.paired_episodes;
    out.candidate_only += d > 0 ? 1 : 0;
    out.baseline_only += d < 0 ? 1 : 0;
    sum += d;
    sum_sq += d * d;
  }
  if (out.paired_episodes > 0) {
    const double n = out.paired_episodes;
    out.paired_difference = sum / n;
    out.paired_se =
        n > 1 ? std::sqrt(std::max(0.0, (sum_sq - n * out.paired_difference * out.paired_difference) / (n * (n - 1))))
              : 0.0;
  }
  return out;
}

std::string FormatComparison(const Comparison& c, const std::string& baseline_name, const std::string& candidate_name,
                             double min_rate, double min_ratio, double sigmas, double within) {
  std::ostringstream o;
  o << "| task | " << baseline_name << " | " << candidate_name << " |\n|---|---|---|\n";
  for (size_t i = 0; i < c.tasks.size(); ++i) {
    o << "| " << c.tasks[i] << " | " << Fmt(c.baseline_task[i], 2) << " | " << Fmt(c.candidate_task[i], 2) << " |\n";
  }
  o << "| **mean** | **" << Fmt(c.baseline, 3) << " ± " << Fmt(c.baseline_se, 3) << "** | **" << Fmt(c.candidate, 3)
    << " ± " << Fmt(c.candidate_se, 3) << "** |\n\n";
  auto yes = [](bool v) { return v ? "yes" : "NO"; };
  const double z = c.difference_se > 0 ? c.difference() / c.difference_se : 0.0;
  o << "- " << candidate_name << " " << Fmt(c.candidate, 3) << " vs " << baseline_name << " " << Fmt(c.baseline, 3)
    << " (" << c.candidate_episodes << " and " << c.baseline_episodes << " episodes; ± binomial SE)\n"
    << "- at least " << Fmt(min_rate, 2) << ": " << yes(c.candidate >= min_rate) << "\n"
    << "- at least " << Fmt(min_ratio, 1) << "x the " << baseline_name << " (ratio "
    << (std::isinf(c.ratio()) ? std::string("inf") : Fmt(c.ratio(), 2)) << "): " << yes(c.ratio() >= min_ratio) << "\n"
    << "- difference " << Fmt(c.difference(), 3) << " = " << Fmt(z, 1) << " standard errors (SE "
    << Fmt(c.difference_se, 3) << "), more than " << Fmt(sigmas, 0) << ": " << yes(z > sigmas) << "\n";
  const bool paired =
      c.paired_episodes > 0 && c.paired_episodes == c.baseline_episodes && c.paired_episodes == c.candidate_episodes;
  if (paired) {
    o << "- paired over the same " << c.paired_episodes << " episodes (task, episode, world seed): difference "
      << Fmt(c.paired_difference, 3) << ", SE " << Fmt(c.paired_se, 3) << "; " << c.candidate_only
      << " succeed for the " << candidate_name << " only, " << c.baseline_only << " for the " << baseline_name
      << " only\n";
  }
  if (within > 0) {
    const double se = paired ? c.paired_se : c.difference_se;
    o << "- within " << Fmt(within, 2) << " of the " << baseline_name << ": "
      << yes(std::fabs(c.difference()) <= within) << " (difference " << Fmt(c.difference(), 3) << ", 95 % interval "
      << Fmt(c.difference() - 1.96 * se, 3) << " to " << Fmt(c.difference() + 1.96 * se, 3)
      << (paired ? ", paired" : ", independent") << ")\n";
  }
  return o.str();
}

}  // namespace lift::eval
