// lift-bench-dds: throughput and one-way latency of the project's own DDS
// writer/reader (lift::dds::Writer / Reader, Trajectory QoS profile: reliable,
// keep-all, bounded reader) between two processes, next to ddsperf on the
// same Cyclone config (the embedded deploy/cyclonedds/localhost.xml), for
// each sample size. See docs/benchmarks.md for recorded figures.
//
//   build/bin/lift-bench-dds                      # 200k, 1M, 4M, 32M; ~1.5 min
//   build/bin/lift-bench-dds --sizes 4M --seconds 5 --json
//
// Throughput: the writer writes back to back for --seconds; the reader
// process counts samples between its first and last receive. Latency: the
// writer paces samples (--latency-seconds, rate scaled to the size) and the
// reader subtracts the CLOCK_MONOTONIC send stamp (same host) from its
// receive time. ddsperf: "sub" + "pub size S" (-k all) for throughput,
// "pong" + "ping size S" for latency (round trip / 2).
#include "bench.h"

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "lift/common/cli.h"
#include "lift/common/logging.h"
#include "lift/common/version.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/participant.h"
#include "lift/dds/seq.h"
#include "subprocess.h"

namespace lift::dds::probe {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

size_t ParseSize(const std::string& text) {
  size_t pos = 0;
  const double value = std::stod(text, &pos);
  std::string unit = text.substr(pos);
  std::transform(unit.begin(), unit.end(), unit.begin(), ::tolower);
  double mult = 1;
  if (unit == "k" || unit == "kb")
    mult = 1e3;
  else if (unit == "kib")
    mult = 1024;
  else if (unit == "m" || unit == "mb")
    mult = 1e6;
  else if (unit == "mib")
    mult = 1024 * 1024;
  else if (!unit.empty() && unit != "b")
    throw std::invalid_argument("bad size '" + text + "'");
  return static_cast<size_t>(value * mult);
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(q * v.size())) - (q > 0 ? 1 : 0));
  return v[i];
}

std::string Fmt(double v, const char* format) {
  if (std::isnan(v)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, v);
  return buffer;
}

// Reader side bound: the profile's 64 samples, but at most ~256 MB held.
int MaxSamplesFor(size_t size) {
  return static_cast<int>(std::clamp<size_t>((256u << 20) / std::max<size_t>(size, 1), 4, 64));
}

int g_reader_max_samples = 0;    // --reader-max-samples override (experiments)
double g_latency_budget_us = 0;  // --latency-budget-us: our writer's budget (0 = synchronous write)

ReaderOptions BenchReaderOptions(size_t size) {
  ReaderOptions o;
  o.max_samples = g_reader_max_samples > 0 ? g_reader_max_samples : MaxSamplesFor(size);
  return o;
}

std::string g_cyclone_config;  // --cyclone-config ("" = embedded localhost.xml)

// Per-topic adapters: where the payload, the send stamp, the sequence number
// and the end marker live in each benchmarked type.
struct BenchStorage {
  std::vector<uint16_t> actions = std::vector<uint16_t>(1, 0);
  std::vector<float> zeros = std::vector<float>(1, 0.0f);
  std::vector<uint8_t> done = std::vector<uint8_t>(1, 0);
};
void Prepare(lift_msgs_Trajectory* t, const std::string& run, const std::vector<uint8_t>& payload, BenchStorage* st) {
  *t = lift_msgs_Trajectory{};
  SetString(t->run_id, run);
  t->num_steps = 1;
  Borrow(&t->frames, payload);
  Borrow(&t->actions, st->actions);
  Borrow(&t->log_probs, st->zeros);
  Borrow(&t->values, st->zeros);
  Borrow(&t->done, st->done);
}
void Stamp(lift_msgs_Trajectory* t, uint64_t seq, int64_t ns) {
  t->seq = seq;
  t->episode_id = static_cast<uint64_t>(ns);
}
void MarkEnd(lift_msgs_Trajectory* t) {
  t->last_segment = true;
  t->frames._length = 0;
}
bool IsEnd(const lift_msgs_Trajectory& t) { return t.last_segment; }
size_t PayloadLength(const lift_msgs_Trajectory& t) { return t.frames._length; }
int64_t StampOf(const lift_msgs_Trajectory& t) { return static_cast<int64_t>(t.episode_id); }
uint64_t SeqOf(const lift_msgs_Trajectory& t) { return t.seq; }
std::string PartitionFor(const lift_msgs_Trajectory*, const std::string& run) { return ShardPartition(run, 0); }

void Prepare(lift_msgs_Weights* w, const std::string& run, const std::vector<uint8_t>& payload, BenchStorage*) {
  *w = lift_msgs_Weights{};
  SetString(w->model_name, "bench");
  SetString(w->run_id, run);
  Borrow(&w->blob, payload);
}
void Stamp(lift_msgs_Weights* w, uint64_t seq, int64_t ns) {
  w->version = seq;
  w->learner_incarnation = static_cast<uint64_t>(ns);
}
// Another instance: keep-last 1 per instance never overwrites the marker.
void MarkEnd(lift_msgs_Weights* w) {
  SetString(w->model_name, "end");
  w->blob._length = 0;
}
bool IsEnd(const lift_msgs_Weights& w) { return GetString(w.model_name) == "end"; }
size_t PayloadLength(const lift_msgs_Weights& w) { return w.blob._length; }
int64_t StampOf(const lift_msgs_Weights& w) { return static_cast<int64_t>(w.learner_incarnation); }
uint64_t SeqOf(const lift_msgs_Weights& w) { return w.version; }
std::string PartitionFor(const lift_msgs_Weights*, const std::string& run) { return RunPartition(run); }

// The reader process: counts samples until the writer's end marker. With
// per_sample it also reports each sample's (seq, one-way latency), so the
// writer can split the latency into its own part and the delivery.
template <typename T>
int RunReader(uint32_t domain, const std::string& run, size_t size, double max_seconds, bool per_sample) {
  ParticipantPtr pp = MakeParticipant({domain, g_cyclone_config});
  Reader<T> reader(pp, PartitionFor(static_cast<T*>(nullptr), run), BenchReaderOptions(size));
  std::cout << json{{"event", "ready"}}.dump() << "\n" << std::flush;
  std::vector<double> latency_us;
  json samples = json::array();
  uint64_t received = 0;
  int64_t first_ns = 0;
  int64_t last_ns = 0;
  bool done = false;
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(max_seconds));
  while (!done && Clock::now() < deadline) {
    Result<int> n = reader.Take(
        [&](const T& t, const dds_sample_info_t&) {
          const int64_t now = NowNs();
          if (IsEnd(t)) {
            done = true;
            return;
          }
          if (PayloadLength(t) != size) return;
          if (received == 0) first_ns = now;
          last_ns = now;
          ++received;
          latency_us.push_back(static_cast<double>(now - StampOf(t)) / 1e3);
          if (per_sample) samples.push_back({SeqOf(t), latency_us.back()});
        },
        std::chrono::milliseconds(200));
    if (!n.ok()) {
      Log()->error("{}", n.status().ToString());
      return kExitFailure;
    }
  }
  const double seconds = static_cast<double>(last_ns - first_ns) / 1e9;
  json result{{"event", "result"},
              {"received", received},
              {"seconds", seconds},
              {"samples_per_s", received > 1 && seconds > 0 ? (received - 1) / seconds : 0.0},
              {"p50_us", Percentile(latency_us, 0.5)},
              {"p99_us", Percentile(latency_us, 0.99)},
              {"complete", done}};
  if (per_sample) result["samples"] = std::move(samples);
  std::cout << result.dump() << "\n" << std::flush;
  return done ? kExitOk : 3;
}

struct Measure {
  double samples_per_s = NAN;
  double mb_per_s = NAN;
  double p50_us = NAN;
  double p99_us = NAN;
  std::string note;
};

json Quantiles(const std::vector<double>& v) {
  return {{"p50_us", Percentile(v, 0.5)},
          {"p99_us", Percentile(v, 0.99)},
          {"max_us", v.empty() ? NAN : *std::max_element(v.begin(), v.end())}};
}

// Splits each sample's one-way latency (reader's [seq, us] pairs) into the
// writer's part (stamp -> dds_write returned: serialization, the write path
// and any blocking) and the delivery (write returned -> the reader took it:
// the receive thread, reassembly, the waitset wake-up, deserialization), and
// names the slowest 1 % of samples (are they the first, warm-up ones?).
json SplitLatency(const json& samples, const std::vector<double>& write_us_by_seq) {
  struct Row {
    uint64_t seq;
    double total, write;
  };
  std::vector<Row> rows;
  for (const json& pair : samples) {
    const uint64_t seq = pair[0].get<uint64_t>();
    if (seq >= write_us_by_seq.size()) continue;
    rows.push_back({seq, pair[1].get<double>(), write_us_by_seq[seq]});
  }
  std::vector<double> total, write, delivery;
  for (const Row& r : rows) {
    total.push_back(r.total);
    write.push_back(r.write);
    delivery.push_back(r.total - r.write);
  }
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.total > b.total; });
  json slowest = json::array();
  const size_t top = std::min(rows.size(), std::max<size_t>(1, rows.size() / 100));
  for (size_t i = 0; i < top; ++i) {
    slowest.push_back({{"seq", rows[i].seq}, {"total_us", rows[i].total}, {"write_us", rows[i].write}});
  }
  return {{"n", rows.size()},
          {"total", Quantiles(total)},
          {"write", Quantiles(write)},
          {"delivery", Quantiles(delivery)},
          {"slowest", slowest}};
}

std::string SelfExe() {
  char path[4096];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof(path) - 1);
  if (n <= 0) throw std::runtime_error("cannot resolve /proc/self/exe");
  path[n] = '\0';
  return path;
}

// One run of our writer against a reader process. rate_hz 0: back to back.
template <typename T>
Result<json> RunOurs(const std::string& topic, uint32_t domain, const std::string& run, size_t size, double seconds,
                     double rate_hz) {
  // Paced (latency) runs report every sample, to split its latency.
  const bool per_sample = rate_hz > 0;
  std::vector<std::string> reader_args{SelfExe(),
                                       "--role",
                                       "reader",
                                       "--topic",
                                       topic,
                                       "--domain",
                                       std::to_string(domain),
                                       "--run",
                                       run,
                                       "--size",
                                       std::to_string(size),
                                       "--max-seconds",
                                       std::to_string(seconds + 30),
                                       "--reader-max-samples",
                                       std::to_string(g_reader_max_samples),
                                       "--cyclone-config",
                                       g_cyclone_config};
  if (per_sample) reader_args.push_back("--per-sample");
  Subprocess child(reader_args);
  if (!child.WaitForLine("\"ready\"", std::chrono::seconds(15))) {
    return Status::Unavailable("bench reader did not start");
  }
  ParticipantPtr pp = MakeParticipant({domain, g_cyclone_config});
  WriterOptions wo;
  wo.max_blocking = std::chrono::seconds(1);
  wo.latency_budget = std::chrono::nanoseconds(static_cast<int64_t>(g_latency_budget_us * 1e3));
  Writer<T> writer(pp, PartitionFor(static_cast<T*>(nullptr), run), wo);
  if (Status s = writer.WaitForReaders(1, std::chrono::seconds(15)); !s.ok()) return s;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::vector<uint8_t> frames(size);
  for (size_t i = 0; i < size; ++i) frames[i] = static_cast<uint8_t>(i * 131);
  BenchStorage storage;
  T t;
  Prepare(&t, run, frames, &storage);
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  auto next = Clock::now();
  const auto period = rate_hz > 0
                          ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz))
                          : Clock::duration(0);
  uint64_t written = 0;
  uint64_t timeouts = 0;
  std::vector<double> write_us;
  std::vector<double> write_us_by_seq;  // successful writes, index = seq
  // At least kMinSamples for a rate, even when one sample takes seconds
  // (32 MB on a loaded machine), but never past a hard bound.
  constexpr uint64_t kMinSamples = 6;
  const auto hard_end = end + std::chrono::seconds(30);
  while (Clock::now() < end || (written < kMinSamples && Clock::now() < hard_end)) {
    const int64_t stamp = NowNs();
    Stamp(&t, written, stamp);
    Status s = writer.Write(t);
    write_us.push_back(static_cast<double>(NowNs() - stamp) / 1e3);
    if (s.IsTimeout()) {
      ++timeouts;  // reader full: back-pressure, try again
      continue;
    }
    if (!s.ok()) return s;
    write_us_by_seq.push_back(write_us.back());
    ++written;
    if (rate_hz > 0) {
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
  // End marker (small: frames of another size are not counted).
  MarkEnd(&t);
  if (Status s = writer.WriteWithRetry(t, std::chrono::seconds(10)); !s.ok()) return s;
  (void)writer.WaitForAcks(std::chrono::seconds(10));
  std::optional<std::string> line = child.WaitForLine("\"result\"", std::chrono::seconds(30));
  const int rc = child.Wait(std::chrono::seconds(5));
  rusage self{};
  rusage children{};
  getrusage(RUSAGE_SELF, &self);
  getrusage(RUSAGE_CHILDREN, &children);
  auto cpu = [](const rusage& r) {
    return r.ru_utime.tv_sec + r.ru_stime.tv_sec + (r.ru_utime.tv_usec + r.ru_stime.tv_usec) / 1e6;
  };
  if (!line) return Status::Timeout("bench reader gave no result (exit " + std::to_string(rc) + ")");
  json result = json::parse(*line);
  result["written"] = written;
  result["write_timeouts"] = timeouts;
  result["cpu_writer_s_cumulative"] = cpu(self);
  result["cpu_readers_s_cumulative"] = cpu(children);
  result["write_p50_us"] = Percentile(write_us, 0.5);
  result["write_p99_us"] = Percentile(write_us, 0.99);
  if (per_sample && result.contains("samples")) {
    result["latency_split"] = SplitLatency(result["samples"], write_us_by_seq);
    result.erase("samples");
  }
  return result;
}

std::string g_config_file;  // the embedded config, for ddsperf

std::map<std::string, std::string> DdsperfEnv() { return {{"CYCLONEDDS_URI", "file://" + g_config_file}}; }

// ddsperf sub + pub: samples/s from the sub's per-second totals, skipping
// the first (discovery, warm-up) and last (partial) report.
Result<double> DdsperfThroughput(const std::string& ddsperf, uint32_t domain, size_t size, double seconds) {
  const std::string d = std::to_string(domain);
  const int sub_s = static_cast<int>(std::ceil(seconds)) + 3;
  Subprocess sub({ddsperf, "-i", d, "-k", "all", "-D", std::to_string(sub_s), "sub", "waitset"}, DdsperfEnv(),
                 "/dev/null");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Subprocess pub({ddsperf, "-i", d, "-k", "all", "-D", std::to_string(static_cast<int>(std::ceil(seconds)) + 1), "pub",
                  "size", std::to_string(size)},
                 DdsperfEnv(), "/dev/null");
  pub.Wait(std::chrono::seconds(sub_s + 10));
  sub.Wait(std::chrono::seconds(sub_s + 10));
  static const std::regex kLine(R"(^\[\d+\]\s+([\d.]+)\s+size (\d+) total (\d+) lost (\d+) delta (\d+))");
  // Lines with data; the first (discovery, warm-up) and last (partial) are
  // dropped when there are enough.
  std::vector<std::pair<double, double>> points;  // (time, total)
  for (const std::string& line : sub.lines()) {
    std::smatch m;
    if (std::regex_search(line, m, kLine) && std::stoull(m[5]) > 0) {
      points.emplace_back(std::stod(m[1]), std::stod(m[3]));
    }
  }
  if (points.size() < 2) {
    return Status::Unavailable("ddsperf sub printed " + std::to_string(points.size()) + " rate lines");
  }
  const bool trim = points.size() >= 4;
  const auto& a = trim ? points[1] : points.front();
  const auto& b = trim ? points[points.size() - 2] : points.back();
  if (b.first <= a.first) return Status::Unavailable("ddsperf rate lines without progress");
  return (b.second - a.second) / (b.first - a.first);
}

struct DdsperfLatencyResult {
  double p50_us = NAN;
  double p99_us = NAN;
  double round_trips = 0;
};

// ddsperf pong + ping: one-way = round trip / 2. rate_hz 0: back to back
// (the next ping when the pong is in; hot CPUs), from the report with the
// most round trips after the first. rate_hz > 0: paced like lift's latency
// run, over the reports after the first: the median of their p50s and the
// largest of their p99s (each report covers one second, rate_hz samples).
Result<DdsperfLatencyResult> DdsperfLatency(const std::string& ddsperf, uint32_t domain, size_t size, double seconds,
                                            double rate_hz) {
  const std::string d = std::to_string(domain);
  const int ping_s = std::max(3, static_cast<int>(std::ceil(seconds)) + 1);
  Subprocess pong({ddsperf, "-i", d, "-D", std::to_string(ping_s + 3), "pong", "waitset"}, DdsperfEnv(), "/dev/null");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::vector<std::string> ping_args{ddsperf, "-i", d, "-D", std::to_string(ping_s), "ping"};
  if (rate_hz > 0) ping_args.push_back(Fmt(rate_hz, "%.0f") + "Hz");
  ping_args.insert(ping_args.end(), {"size", std::to_string(size), "waitset"});
  Subprocess ping(ping_args, DdsperfEnv(), "/dev/null");
  ping.Wait(std::chrono::seconds(ping_s + 10));
  pong.Kill(SIGTERM);
  pong.Wait(std::chrono::seconds(5));
  static const std::regex kLine(
      R"(size (\d+) mean [\d.]+us min [\d.]+us 50% ([\d.]+)us 90% [\d.]+us 99% ([\d.]+)us max [\d.]+us cnt (\d+))");
  struct Report {
    double p50, p99, cnt;
  };
  std::vector<Report> reports;
  for (const std::string& line : ping.lines()) {
    std::smatch m;
    if (std::regex_search(line, m, kLine)) {
      reports.push_back({std::stod(m[2]) / 2, std::stod(m[3]) / 2, std::stod(m[4])});
    }
  }
  if (reports.empty()) return Status::Unavailable("ddsperf ping printed no latency line");
  if (reports.size() >= 2) reports.erase(reports.begin());  // discovery, warm-up
  DdsperfLatencyResult out;
  if (rate_hz > 0) {
    std::vector<double> p50s;
    out.p99_us = 0;
    for (const Report& r : reports) {
      p50s.push_back(r.p50);
      out.p99_us = std::max(out.p99_us, r.p99);
      out.round_trips += r.cnt;
    }
    out.p50_us = Percentile(p50s, 0.5);
  } else {
    const Report& best = *std::max_element(reports.begin(), reports.end(),
                                           [](const Report& x, const Report& y) { return x.cnt < y.cnt; });
    out = {best.p50, best.p99, best.cnt};
  }
  return out;
}

// Kernel UDP receive-buffer overflows (all sockets), to spot dropped packets.
uint64_t UdpRcvbufErrors() {
  std::ifstream in("/proc/net/snmp");
  std::string header;
  std::string values;
  while (std::getline(in, header)) {
    if (header.rfind("Udp:", 0) != 0) continue;
    if (!std::getline(in, values)) break;
    std::istringstream h(header);
    std::istringstream v(values);
    std::string name;
    std::string value;
    while (h >> name && v >> value) {
      if (name == "RcvbufErrors") return std::stoull(value);
    }
  }
  return 0;
}

// "min/median/max" of the rounds, "-" when there are none.
std::string Spread(const std::vector<double>& v, const char* format) {
  if (v.empty()) return "-";
  return Fmt(*std::min_element(v.begin(), v.end()), format) + "/" + Fmt(Percentile(v, 0.5), format) + "/" +
         Fmt(*std::max_element(v.begin(), v.end()), format);
}

// The machine's load (1, 5, 15 min averages) as /proc/loadavg says it.
std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  if (!(in >> a >> b >> c)) return "unknown";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.2f %.2f %.2f", a, b, c);
  return buffer;
}

std::string SizeName(size_t size) {
  if (size >= 1000000 && size % 1000000 == 0) return std::to_string(size / 1000000) + " MB";
  if (size >= 1000 && size % 1000 == 0) return std::to_string(size / 1000) + " KB";
  return std::to_string(size) + " B";
}

}  // namespace

int BenchMain(int argc, char** argv) {
  return RunMain("bench-dds", [&]() -> int {
    CLI::App app{"lift-bench-dds: the project's DDS writer/reader vs ddsperf, same config"};
    std::string role = "main";
    std::string sizes_text = "200k,1M,4M,32M";
    double seconds = 2;
    double latency_seconds = 2;
    int rounds = 3;
    std::string ddsperf = "/usr/bin/ddsperf";
    uint32_t domain = 0;
    std::string run;
    std::string topic = "trajectory";
    size_t size = 0;
    double max_seconds = 60;
    bool json_lines = false;
    bool per_sample = false;
    double latency_rate = 0;
    std::string log_level;
    app.add_option("--role", role, "main | reader (internal)");
    app.add_option("--sizes", sizes_text, "comma-separated sample sizes (k/M = 1e3/1e6, KiB/MiB)");
    app.add_option("--seconds", seconds, "throughput run per size and side");
    app.add_option("--latency-seconds", latency_seconds, "paced latency run per size and side");
    app.add_option("--cyclone-config", g_cyclone_config,
                   "Cyclone XML for both sides (default: the embedded localhost.xml)");
    app.add_option("--rounds", rounds, "interleaved throughput rounds per size (median)");
    app.add_option("--ddsperf", ddsperf, "ddsperf binary ('' to skip)");
    app.add_option("--domain", domain, "DDS domain (default: 200 + pid % 30)");
    app.add_option("--run", run, "run id / partition prefix (internal)");
    app.add_option("--size", size, "sample size (internal)");
    app.add_option("--topic", topic, "trajectory | weights (internal)");
    app.add_option("--max-seconds", max_seconds, "reader deadline (internal)");
    app.add_option("--reader-max-samples", g_reader_max_samples,
                   "reader resource limit (default: 64, at most ~256 MB held)");
    app.add_option("--latency-rate", latency_rate,
                   "paced latency rate in Hz (default: ~20 MB/s, 2..50 Hz; more samples make a steadier p99)");
    app.add_option("--latency-budget-us", g_latency_budget_us,
                   "our writer's latency budget in us: > 0 is Cyclone's asynchronous write (default 0: synchronous)");
    app.add_flag("--per-sample", per_sample, "report every sample's latency (internal)");
    app.add_flag("--json", json_lines, "also print one JSON line per size");
    app.add_option("--log-level", log_level, "log level");
    app.set_version_flag("--version", std::string("lift ") + LIFT_VERSION);
    LIFT_PARSE_CLI(app, argc, argv);
    InitLogging({"bench-dds", 0, log_level.empty() ? "warn" : log_level, ""});
    if (role == "reader") {
      return topic == "weights" ? RunReader<lift_msgs_Weights>(domain, run, size, max_seconds, per_sample)
                                : RunReader<lift_msgs_Trajectory>(domain, run, size, max_seconds, per_sample);
    }
    if (domain == 0) domain = 200 + static_cast<uint32_t>(getpid() % 30);
    if (run.empty()) run = "bench" + std::to_string(getpid());

    // ddsperf gets the very config our participants use (embedded copy).
    const bool own_config_file = g_cyclone_config.empty();
    g_config_file = g_cyclone_config;
    if (own_config_file) {
      g_config_file = "/tmp/lift-bench-dds-" + std::to_string(getpid()) + ".xml";
      std::ofstream out(g_config_file);
      out << DefaultCycloneConfig();
    }
    const bool have_ddsperf = !ddsperf.empty() && access(ddsperf.c_str(), X_OK) == 0;
    if (!ddsperf.empty() && !have_ddsperf) {
      std::fprintf(stderr,
                   "lift-bench-dds: %s not found (apt-get install cyclonedds-tools); "
                   "measuring lift only\n",
                   ddsperf.c_str());
    }
    std::vector<size_t> sizes;
    std::stringstream list(sizes_text);
    for (std::string item; std::getline(list, item, ',');) sizes.push_back(ParseSize(item));

    std::printf(
        "lift-bench-dds: domain %u, config = %s, %d x %.0f s throughput (median) + "
        "%.0f s latency per size and side\n",
        domain, own_config_file ? "embedded deploy/cyclonedds/localhost.xml" : g_cyclone_config.c_str(), rounds,
        seconds, latency_seconds);
    std::printf("%-8s | %-30s | %-30s | %s\n", "size", "lift: samples/s  MB/s  p50/p99 ms",
                "ddsperf: samples/s  MB/s  p50/p99 ms", "ratio");
    int failures = 0;
    for (size_t s : sizes) {
      Measure ours;
      Measure theirs;
      // Interleaved rounds, medians: the machine is shared and noisy, so
      // both sides must see the same conditions.
      std::vector<double> ours_rates;
      std::vector<double> theirs_rates;
      for (int round = 0; round < rounds; ++round) {
        const uint64_t before = UdpRcvbufErrors();
        Result<json> tp = RunOurs<lift_msgs_Trajectory>(
            "trajectory", domain, run + "t" + std::to_string(round) + "_" + std::to_string(s), s, seconds, 0);
        if (tp.ok()) {
          (*tp)["udp_rcvbuf_errors"] = UdpRcvbufErrors() - before;
          Log()->info("lift {} B round {}: {}", s, round, tp->dump());
          ours_rates.push_back((*tp)["samples_per_s"].get<double>());
        } else {
          ours.note = tp.status().ToString();
          ++failures;
        }
        if (have_ddsperf) {
          const uint64_t dbefore = UdpRcvbufErrors();
          // ddsperf reports once a second: give big samples enough seconds.
          Result<double> dtp = DdsperfThroughput(ddsperf, domain, s, s >= 16000000 ? std::max(seconds, 8.0) : seconds);
          if (dtp.ok()) {
            Log()->info("ddsperf {} B round {}: {:.1f} samples/s, udp_rcvbuf_errors {}", s, round, *dtp,
                        UdpRcvbufErrors() - dbefore);
            theirs_rates.push_back(*dtp);
          } else {
            theirs.note = dtp.status().ToString();
          }
        }
      }
      ours.samples_per_s = Percentile(ours_rates, 0.5);
      ours.mb_per_s = ours.samples_per_s * static_cast<double>(s) / 1e6;
      theirs.samples_per_s = Percentile(theirs_rates, 0.5);
      theirs.mb_per_s = theirs.samples_per_s * static_cast<double>(s) / 1e6;
      // Latency at a low paced rate (~20 MB/s, 2..50 Hz), on the profile the
      // project uses at that size: Trajectory (keep-all) up to 1 MB, Weights
      // (keep-last 1, like ddsperf ping) from 4 MB.
      const double rate = latency_rate > 0 ? latency_rate : std::clamp(20e6 / static_cast<double>(s), 2.0, 50.0);
      const bool weights_sized = s >= 4000000;
      const std::string lat_run = run + "l" + std::to_string(s);
      json lat_split;
      std::optional<DdsperfLatencyResult> ddsperf_hot;
      Result<json> lat = weights_sized
                             ? RunOurs<lift_msgs_Weights>("weights", domain, lat_run, s, latency_seconds, rate)
                             : RunOurs<lift_msgs_Trajectory>("trajectory", domain, lat_run, s, latency_seconds, rate);
      if (lat.ok()) {
        Log()->info("lift {} B latency at {:.0f} Hz: {}", s, rate, lat->dump());
        ours.p50_us = (*lat)["p50_us"].get<double>();
        ours.p99_us = (*lat)["p99_us"].get<double>();
        if (lat->contains("latency_split")) lat_split = (*lat)["latency_split"];
      } else {
        ours.note += " " + lat.status().ToString();
        ++failures;
      }
      if (have_ddsperf) {
        // Like for like: ddsperf pinging at lift's paced rate; and its
        // back-to-back ping-pong (hot CPUs, what ddsperf reports by default).
        Result<DdsperfLatencyResult> dlat = DdsperfLatency(ddsperf, domain, s, latency_seconds, rate);
        if (dlat.ok()) {
          theirs.p50_us = dlat->p50_us;
          theirs.p99_us = dlat->p99_us;
        } else {
          theirs.note += " " + dlat.status().ToString();
        }
        Result<DdsperfLatencyResult> hot = DdsperfLatency(ddsperf, domain, s, latency_seconds, 0);
        if (hot.ok()) ddsperf_hot = *hot;
      }
      const double ratio = ours.samples_per_s / theirs.samples_per_s;
      // Per-round ratios (round i of lift against round i of ddsperf, run
      // back to back): their spread says whether one run can tell a gap
      // from noise.
      std::vector<double> round_ratios;
      for (size_t i = 0; i < std::min(ours_rates.size(), theirs_rates.size()); ++i) {
        if (theirs_rates[i] > 0) round_ratios.push_back(ours_rates[i] / theirs_rates[i]);
      }
      std::printf("%-8s | %9s %8s %5s/%-6s | %9s %8s %5s/%-6s | %s%s%s\n", SizeName(s).c_str(),
                  Fmt(ours.samples_per_s, "%.0f").c_str(), Fmt(ours.mb_per_s, "%.0f").c_str(),
                  Fmt(ours.p50_us / 1e3, "%.2f").c_str(), Fmt(ours.p99_us / 1e3, "%.2f").c_str(),
                  Fmt(theirs.samples_per_s, "%.0f").c_str(), Fmt(theirs.mb_per_s, "%.0f").c_str(),
                  Fmt(theirs.p50_us / 1e3, "%.2f").c_str(), Fmt(theirs.p99_us / 1e3, "%.2f").c_str(),
                  Fmt(ratio, "%.2f").c_str(), ours.note.empty() ? "" : "  lift: ",
                  (ours.note + (theirs.note.empty() ? "" : " ddsperf: " + theirs.note)).c_str());
      std::printf(
          "%-8s   spread over %d rounds (min/median/max): lift %s, ddsperf %s samples/s; "
          "ratio %s; load %s\n",
          "", rounds, Spread(ours_rates, "%.0f").c_str(), Spread(theirs_rates, "%.0f").c_str(),
          Spread(round_ratios, "%.2f").c_str(), LoadAverage().c_str());
      if (!lat_split.is_null()) {
        auto ms = [&](const char* part) {
          const json& q = lat_split[part];
          return Fmt(q["p50_us"].get<double>() / 1e3, "%.2f") + "/" + Fmt(q["p99_us"].get<double>() / 1e3, "%.2f") +
                 "/" + Fmt(q["max_us"].get<double>() / 1e3, "%.2f");
        };
        std::string slowest;
        for (const json& r : lat_split["slowest"]) {
          slowest += (slowest.empty() ? "" : ",") + std::to_string(r["seq"].get<uint64_t>());
        }
        std::printf(
            "%-8s   lift latency, %zu samples at %.0f Hz, ms p50/p99/max: total %s = writer %s + delivery %s; "
            "slowest 1%%: seq %s\n",
            "", lat_split["n"].get<size_t>(), rate, ms("total").c_str(), ms("write").c_str(), ms("delivery").c_str(),
            slowest.c_str());
      }
      if (ddsperf_hot) {
        std::printf(
            "%-8s   ddsperf latency back to back (ping-pong, hot CPUs): %s/%s ms p50/p99 over %.0f round trips\n", "",
            Fmt(ddsperf_hot->p50_us / 1e3, "%.3f").c_str(), Fmt(ddsperf_hot->p99_us / 1e3, "%.3f").c_str(),
            ddsperf_hot->round_trips);
      }
      std::fflush(stdout);
      if (json_lines) {
        std::cout << json{{"size", s},
                          {"lift",
                           {{"samples_per_s", ours.samples_per_s},
                            {"mb_per_s", ours.mb_per_s},
                            {"p50_us", ours.p50_us},
                            {"p99_us", ours.p99_us}}},
                          {"ddsperf",
                           {{"samples_per_s", theirs.samples_per_s},
                            {"mb_per_s", theirs.mb_per_s},
                            {"p50_us", theirs.p50_us},
                            {"p99_us", theirs.p99_us}}},
                          {"ratio", ratio},
                          {"rounds",
                           {{"lift_samples_per_s", ours_rates},
                            {"ddsperf_samples_per_s", theirs_rates},
                            {"ratio", round_ratios}}},
                          {"latency_split", lat_split},
                          {"ddsperf_back_to_back", ddsperf_hot ? json{{"p50_us", ddsperf_hot->p50_us},
                                                                      {"p99_us", ddsperf_hot->p99_us},
                                                                      {"round_trips", ddsperf_hot->round_trips}}
                                                               : json()},
                          {"loadavg", LoadAverage()}}
                         .dump()
                  << "\n"
                  << std::flush;
      }
    }
    if (own_config_file) std::remove(g_config_file.c_str());
    std::printf(
        "MB = 1e6 bytes. Latency columns: one-way at the same paced rate (lift: measured; ddsperf: ping "
        "round trip / 2, p99 the largest of its per-second reports).\n");
    return failures == 0 ? kExitOk : kExitFailure;
  });
}

}  // namespace lift::dds::probe
