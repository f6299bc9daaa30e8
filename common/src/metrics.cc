#include "lift/common/metrics.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "lift/common/files.h"
#include "lift/common/logging.h"
#include "tensorboard.pb.h"

namespace lift {
namespace {

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;  // Castagnoli, reflected
    table[i] = c;
  }
  return table;
}

double WallTime() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

void PutLe(std::string* out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

uint64_t GetLe(const char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= uint64_t{static_cast<unsigned char>(p[i])} << (8 * i);
  return v;
}

// CSV cell: quoted only when it holds a separator, quote or newline.
std::string CsvCell(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(cell);
  return cells;
}

std::string FormatValue(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

}  // namespace

uint32_t Crc32c(const void* data, size_t n) {
  static const std::array<uint32_t, 256> table = MakeCrcTable();
  const auto* p = static_cast<const unsigned char*>(data);
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

uint32_t MaskedCrc32c(const void* data, size_t n) {
  const uint32_t crc = Crc32c(data, n);
  return ((crc >> 15) | (crc << 17)) + 0xA282EAD8u;
}

namespace {

// TFRecord: uint64 length, masked crc32c(length), data, masked crc32c(data).
std::string FrameRecord(const std::string& data) {
  std::string out;
  PutLe(&out, data.size(), 8);
  PutLe(&out, MaskedCrc32c(out.data(), 8), 4);
  out += data;
  PutLe(&out, MaskedCrc32c(data.data(), data.size()), 4);
  return out;
}

// The payloads of a TFRecord file. A damaged record throws, naming it; a
// record cut short at the end (a process killed mid-write) throws too,
// unless `truncated_tail` is given: then it is set and the records before
// it are returned.
std::vector<std::string> ReadRecords(const std::string& path, bool* truncated_tail = nullptr) {
  Result<std::string> bytes = ReadFile(path);
  if (!bytes.ok()) throw std::runtime_error(bytes.status().ToString());
  const std::string& data = *bytes;
  std::vector<std::string> out;
  size_t pos = 0;
  while (pos < data.size()) {
    const std::string where = path + ": record " + std::to_string(out.size()) + " at byte " + std::to_string(pos);
    const bool short_header = data.size() - pos < 12;
    const uint64_t length = short_header ? 0 : GetLe(data.data() + pos, 8);
    if (!short_header && MaskedCrc32c(data.data() + pos, 8) != static_cast<uint32_t>(GetLe(data.data() + pos + 8, 4))) {
      throw std::runtime_error(where + ": bad length CRC");
    }
    if (short_header || data.size() - pos - 12 < length + 4) {
      if (truncated_tail == nullptr)
        throw std::runtime_error(where + (short_header ? ": truncated header" : ": truncated data"));
      *truncated_tail = true;
      break;
    }
    const char* payload = data.data() + pos + 12;
    if (MaskedCrc32c(payload, length) != static_cast<uint32_t>(GetLe(payload + length, 4))) {
      throw std::runtime_error(where + ": bad data CRC");
    }
    out.emplace_back(payload, length);
    pos += 12 + length + 4;
  }
  return out;
}

}  // namespace

MetricsWriter::MetricsWriter(const std::string& directory, const std::string& role) : role_(role) {
  MakeDirs(directory);
  char host[256] = {0};
  if (gethostname(host, sizeof(host) - 1) != 0) std::strcpy(host, "localhost");
  const auto seconds = static_cast<long long>(WallTime());
  // A restarted process in the same second must not overwrite the old file.
  const std::string base = directory + "/events.out.tfevents." + std::to_string(seconds) + "." + host + "." + role;
  event_path_ = base;
  for (int i = 1; std::filesystem::exists(event_path_); ++i) {
    event_path_ = base + "." + std::to_string(i);
  }
  events_.open(event_path_, std::ios::binary | std::ios::out);
  if (!events_) throw std::runtime_error("cannot create event file '" + event_path_ + "'");

  // A restarted process appends to its CSV with the columns already there.
  csv_path_ = directory + "/" + role + ".csv";
  bool has_header = false;
  if (std::ifstream existing(csv_path_); existing) {
    std::string header;
    if (std::getline(existing, header) && !header.empty()) {
      std::vector<std::string> cells = SplitCsvLine(header);
      if (cells.size() >= 2 && cells[0] == "step" && cells[1] == "wall_time") {
        csv_columns_.assign(cells.begin() + 2, cells.end());
        has_header = true;
      }
    }
  }
  csv_.open(csv_path_, has_header ? std::ios::app : std::ios::trunc | std::ios::out);
  if (!csv_) throw std::runtime_error("cannot create CSV file '" + csv_path_ + "'");
  if (has_header) header_written_ = true;

  tensorboard::Event version;
  version.set_wall_time(WallTime());
  version.set_file_version("brain.Event:2");
  WriteRecord(version.SerializeAsString());
  events_.flush();
  if (!events_) throw std::runtime_error("cannot write event file '" + event_path_ + "'");
}

MetricsWriter::~MetricsWriter() = default;

int MetricsWriter::DropRowsAfter(int64_t step) {
  csv_.close();
  std::string kept;
  int dropped = 0;
  {
    std::ifstream in(csv_path_);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (!first && !line.empty()) {
        char* end = nullptr;
        const long long row_step = std::strtoll(line.c_str(), &end, 10);
        if (end != line.c_str() && row_step > step) {
          ++dropped;
          continue;
        }
      }
      first = false;
      kept += line + "\n";
    }
  }
  if (dropped > 0) WriteFileAtomic(csv_path_, kept);
  csv_.open(csv_path_, std::ios::app);
  if (!csv_) throw std::runtime_error("cannot reopen CSV file '" + csv_path_ + "'");
  TrimEarlierEventFiles(step);
  return dropped;
}

void MetricsWriter::TrimEarlierEventFiles(int64_t step) {
  namespace fs = std::filesystem;
  const fs::path own(event_path_);
  const std::string role_suffix = "." + role_;
  for (const auto& entry : fs::directory_iterator(own.parent_path())) {
    const std::string name = entry.path().filename().string();
    if (entry.path() == own || name.rfind("events.out.tfevents.", 0) != 0) continue;
    // Only this role's files: "<base>.<role>" or a same-second "<base>.<role>.<n>".
    const size_t at = name.rfind(role_suffix);
    if (at == std::string::npos) continue;
    const std::string rest = name.substr(at + role_suffix.size());
    if (!rest.empty() && (rest[0] != '.' || rest.find_first_not_of("0123456789", 1) != std::string::npos)) continue;
    bool truncated = false;
    std::vector<std::string> records;
    try {
      records = ReadRecords(entry.path().string(), &truncated);
    } catch (const std::exception& e) {
      Log("metrics")->warn("{}: left as it is ({})", entry.path().string(), e.what());
      continue;
    }
    std::string kept;
    int events_dropped = 0;
    for (const std::string& record : records) {
      tensorboard::Event event;
      if (event.ParseFromString(record) && event.has_summary() && event.step() > step) {
        ++events_dropped;
        continue;
      }
      kept += FrameRecord(record);
    }
    if (events_dropped == 0 && !truncated) continue;
    WriteFileAtomic(entry.path().string(), kept);
    Log("metrics")->info("{}: dropped {} event(s) after step {}{}", entry.path().string(), events_dropped, step,
                         truncated ? " and a record cut short" : "");
  }
}

void MetricsWriter::WriteRecord(const std::string& data) {
  const std::string record = FrameRecord(data);
  events_.write(record.data(), static_cast<std::streamsize>(record.size()));
}

void MetricsWriter::Write(int64_t step, const std::map<std::string, double>& scalars) {
  const double now = WallTime();
  tensorboard::Event event;
  event.set_wall_time(now);
  event.set_step(step);
  tensorboard::Summary* summary = event.mutable_summary();
  for (const auto& [tag, value] : scalars) {
    tensorboard::SummaryValue* v = summary->add_value();
    v->set_tag(tag);
    v->set_simple_value(static_cast<float>(value));
  }
  WriteRecord(event.SerializeAsString());
  events_.flush();
  if (!events_) throw std::runtime_error("cannot write event file '" + event_path_ + "'");

  if (!header_written_) {
    for (const auto& [tag, value] : scalars) csv_columns_.push_back(tag);
    csv_ << "step,wall_time";
    for (const std::string& column : csv_columns_) csv_ << "," << CsvCell(column);
    csv_ << "\n";
    header_written_ = true;
  }
  if (!warned_new_tag_) {
    for (const auto& [tag, value] : scalars) {
      if (std::find(csv_columns_.begin(), csv_columns_.end(), tag) == csv_columns_.end()) {
        Log("metrics")->warn(
            "metric '{}' is not a column of {} (columns are fixed by the first "
            "row); it goes to TensorBoard only",
            tag, csv_path_);
        warned_new_tag_ = true;
        break;
      }
    }
  }
  std::ostringstream row;
  row.precision(15);
  row << step << "," << now;
  for (const std::string& column : csv_columns_) {
    row << ",";
    if (auto it = scalars.find(column); it != scalars.end()) row << FormatValue(it->second);
  }
  csv_ << row.str() << "\n";
  csv_.flush();
  if (!csv_) throw std::runtime_error("cannot write CSV file '" + csv_path_ + "'");
}

std::map<std::string, std::vector<std::pair<int64_t, double>>> ReadEventFile(const std::string& path) {
  std::map<std::string, std::vector<std::pair<int64_t, double>>> out;
  const std::vector<std::string> records = ReadRecords(path);
  for (size_t i = 0; i < records.size(); ++i) {
    tensorboard::Event event;
    if (!event.ParseFromString(records[i])) {
      throw std::runtime_error(path + ": record " + std::to_string(i) + ": not an Event proto");
    }
    if (!event.has_summary()) continue;
    for (const tensorboard::SummaryValue& v : event.summary().value()) {
      if (v.value_case() == tensorboard::SummaryValue::kSimpleValue) {
        out[v.tag()].emplace_back(event.step(), v.simple_value());
      }
    }
  }
  return out;
}

}  // namespace lift
