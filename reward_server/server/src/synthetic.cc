#include "lift/reward/synthetic.h"

#include <array>
#include <random>

#include "lift/dds/seq.h"

namespace lift::reward {

void OwnedTrajectory::Bind() {
  dds::Borrow(&msg.frames, frames);
  dds::Borrow(&msg.actions, actions);
  dds::Borrow(&msg.log_probs, log_probs);
  dds::Borrow(&msg.values, values);
  dds::Borrow(&msg.done, done);
}

OwnedTrajectory MakeSyntheticTrajectory(const SyntheticSegment& s) {
  OwnedTrajectory t;
  const int n_frames = s.num_steps + s.window - 1;
  const size_t fb = static_cast<size_t>(s.height) * s.width * 3;
  t.frames.resize(n_frames * fb);
  std::mt19937_64 rng(s.pixel_seed * 0x9E3779B97F4A7C15ULL + 1);
  for (int f = 0; f < n_frames; ++f) {
    // A few coloured blocks over a gradient, moving a little every frame.
    const int bx = static_cast<int>(rng() % s.width), by = static_cast<int>(rng() % s.height);
    const uint8_t r = static_cast<uint8_t>(rng()), g = static_cast<uint8_t>(rng()), b = static_cast<uint8_t>(rng());
    uint8_t* p = t.frames.data() + f * fb;
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) {
        uint8_t* px = p + (static_cast<size_t>(y) * s.width + x) * 3;
        const bool block = std::abs(x - bx) < 8 && std::abs(y - by) < 8;
        px[0] = block ? r : static_cast<uint8_t>(x * 4 + f);
        px[1] = block ? g : static_cast<uint8_t>(y * 4);
        px[2] = block ? b : static_cast<uint8_t>((x + y) * 2);
      }
    }
  }
  t.actions.assign(s.num_steps, 0);
  t.log_probs.assign(s.num_steps, -1.0f);
  t.values.assign(s.num_steps, 0.0f);
  t.done.assign(s.num_steps, lift_msgs_kStepContinues);
  auto& m = t.msg;
  m.actor_id = s.actor_id;
  m.env_id = s.env_id;
  dds::SetString(m.run_id, s.run_id);
  m.incarnation = s.incarnation;
  m.seq = s.seq;
  dds::SetString(m.task_id, s.task_id);
  m.episode_id = s.episode_id;
  m.segment_index = s.segment_index;
  m.last_segment = false;
  m.first_step = static_cast<uint32_t>(s.segment_index) * static_cast<uint32_t>(s.num_steps);
  m.num_steps = static_cast<uint32_t>(s.num_steps);
  m.context_frames = static_cast<uint32_t>(s.window - 1);
  m.height = static_cast<uint16_t>(s.height);
  m.width = static_cast<uint16_t>(s.width);
  m.bootstrap_value = 0;
  m.policy_version = 0;
  t.Bind();
  return t;
}

OwnedTask MakeTask(const std::string& run_id, const std::string& task_id, const std::string& instruction,
                   const std::vector<std::string>& negatives, uint32_t revision) {
  OwnedTask t;
  dds::SetString(t.msg.task_id, task_id);
  dds::SetString(t.msg.run_id, run_id);
  dds::SetString(t.msg.setup, "");
  dds::SetString(t.msg.instruction, instruction);
  dds::SetString(t.msg.backend, "file");
  t.msg.revision = revision;
  dds::BorrowStrings(&t.msg.negatives, negatives, &t.negatives_storage);
  return t;
}

}  // namespace lift::reward
