#include "lift/dds/participant.h"

#include <malloc.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <random>
#include <set>

#include "lift/common/logging.h"
#include "lift/dds/default_config.h"

namespace lift::dds {

dds_return_t CheckRc(dds_return_t rc, const std::string& what) {
  if (rc < 0) throw DdsError(what, rc);
  return rc;
}

Entity::~Entity() {
  if (handle_ > 0) {
    const dds_return_t rc = dds_delete(handle_);
    if (rc < 0 && rc != DDS_RETCODE_ALREADY_DELETED && rc != DDS_RETCODE_BAD_PARAMETER) {
      Log("dds")->warn("dds_delete({}) failed: {}", handle_, dds_strretcode(rc));
    }
  }
}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    Entity discard(handle_);
    handle_ = other.handle_;
    other.handle_ = 0;
  }
  return *this;
}

const std::string& DefaultCycloneConfig() {
  static const std::string config(kEmbeddedLocalhostConfig);
  return config;
}

bool TuneAllocatorForLargeSamples() {
  static const bool tuned = [] {
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    if (tunables != nullptr && std::strstr(tunables, "glibc.malloc.") != nullptr) return false;
    // Both or neither: a fixed mmap threshold alone, or a trim threshold
    // alone (which also fixes the mmap threshold at 128 KiB), measured
    // slower than glibc's dynamic default.
    const bool ok = mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, 64 << 20) == 1;
    if (!ok) Log("dds")->warn("mallopt failed: large samples keep glibc's default allocator settings");
    return ok;
  }();
  return tuned;
}

namespace {
std::mutex g_domain_mutex;
std::set<uint32_t> g_created_domains;  // domains this process configured
}  // namespace

Participant::Participant(const ParticipantOptions& options) : domain_(options.domain) {
  TuneAllocatorForLargeSamples();
  std::string config;
  if (!options.cyclone_config.empty()) {
    std::ifstream probe(options.cyclone_config);
    if (!probe) {
      throw std::runtime_error("cannot read Cyclone DDS config '" + options.cyclone_config + "'");
    }
    config = "file://" + options.cyclone_config;
  } else if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri == nullptr || *uri == '\0') {
    config = DefaultCycloneConfig();
  }
  {
    std::lock_guard<std::mutex> lock(g_domain_mutex);
    if (!config.empty() && g_created_domains.count(domain_) == 0) {
      const dds_entity_t domain = dds_create_domain(domain_, config.c_str());
      // PRECONDITION_NOT_MET: the domain exists already in this process.
      if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
        throw DdsError("dds_create_domain(" + std::to_string(domain_) + ")", domain);
      }
      g_created_domains.insert(domain_);
    }
  }
  const dds_entity_t pp = dds_create_participant(domain_, nullptr, nullptr);
  if (pp < 0) {
    throw DdsError("dds_create_participant(domain " + std::to_string(domain_) +
                       ") (too many processes? raise MaxAutoParticipantIndex; receive buffer above "
                       "net.core.rmem_max?)",
                   pp);
  }
  participant_ = Entity(pp);
}

std::string Participant::Guid() const {
  dds_guid_t guid;
  if (dds_get_guid(handle(), &guid) < 0) return "?";
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (int i = 0; i < 12; ++i) {
    out += kHex[guid.v[i] >> 4];
    out += kHex[guid.v[i] & 15];
  }
  return out;
}

ParticipantPtr MakeParticipant(const ParticipantOptions& options) { return std::make_shared<Participant>(options); }

dds_duration_t ToDdsDuration(Duration d) {
  if (d.count() <= 0) return 0;
  return static_cast<dds_duration_t>(d.count());
}

uint64_t ProcessIncarnation() {
  static const uint64_t incarnation = [] {
    std::random_device device;
    const uint64_t high = device();
    const uint64_t low = device();
    return (high << 32) ^ low ^ static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  }();
  return incarnation;
}

}  // namespace lift::dds
