// RAII over Cyclone DDS C handles, and the one participant per process.
//
// Every create call is checked; a failure throws DdsError naming the entity
// and topic. Handles are move-only and deleted in noexcept destructors
// (DDS_RETCODE_ALREADY_DELETED counts as success: deletion is recursive).
// Children hold a shared_ptr to their Participant, so it outlives them.
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

namespace lift::dds {

using Duration = std::chrono::nanoseconds;

class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& what, dds_return_t rc) : std::runtime_error(what + ": " + dds_strretcode(rc)), rc_(rc) {}
  dds_return_t rc() const { return rc_; }

 private:
  dds_return_t rc_;
};

// Throws DdsError(what) when rc < 0; returns rc otherwise.
dds_return_t CheckRc(dds_return_t rc, const std::string& what);

// A move-only owned entity handle.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity();
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }

 private:
  dds_entity_t handle_ = 0;
};

// An owned dds_qos_t.
class Qos {
 public:
  Qos() : qos_(dds_create_qos()) {}
  ~Qos() { dds_delete_qos(qos_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

struct ParticipantOptions {
  uint32_t domain = 0;
  // Path of a Cyclone XML config. Empty: $CYCLONEDDS_URI when set, else the
  // embedded copy of deploy/cyclonedds/localhost.xml.
  std::string cyclone_config;
};

// Sets glibc malloc for a process that moves MB-sized samples: every
// serialized write, received fragment set and deserialized sample is one
// large block, and with glibc's defaults each of them is a fresh mmap or heap
// growth followed by an munmap or trim, i.e. page faults on every byte
// (measured: 200 KB samples 2.3x, 4 MB 3x the throughput with this; see
// docs/dds.md). Blocks under 32 MiB come from the heap and up to 64 MiB of
// free heap is kept. Once per process, called by the first Participant;
// does nothing when GLIBC_TUNABLES names a malloc tunable (the user's
// choice wins). Returns whether it changed the settings.
bool TuneAllocatorForLargeSamples();

// The process's DDS participant. Create one per process (several in one
// process work too, e.g. in tests).
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  dds_entity_t handle() const { return participant_.get(); }
  uint32_t domain() const { return domain_; }
  // Instance handle and GUID prefix as hex, for logs.
  std::string Guid() const;

 private:
  uint32_t domain_;
  Entity participant_;
};
using ParticipantPtr = std::shared_ptr<Participant>;

ParticipantPtr MakeParticipant(const ParticipantOptions& options);

// The embedded localhost config (deploy/cyclonedds/localhost.xml).
const std::string& DefaultCycloneConfig();

// dds_duration_t from a chrono duration (negative clamps to 0).
dds_duration_t ToDdsDuration(Duration d);

// A random 64-bit id drawn once per process start ("incarnation").
uint64_t ProcessIncarnation();

}  // namespace lift::dds
