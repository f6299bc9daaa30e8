#include "lift/dds/wire.h"

#include <gtest/gtest.h>

namespace lift::wire {
namespace {

TEST(Wire, SceneRoundTrips) {
  Scene v{"milk_cow/12", "run", "milk_cow", 12, {"grass block", "oak log"}, {"cow"}, "bucket", 3, 0xabcdefULL};
  auto e = ToSample(v);
  EXPECT_EQ(e.truncated, "");
  const Scene back = FromSample(e.sample);
  EXPECT_EQ(back.start_state, v.start_state);
  EXPECT_EQ(back.run_id, v.run_id);
  EXPECT_EQ(back.setup, v.setup);
  EXPECT_EQ(back.world_seed, v.world_seed);
  EXPECT_EQ(back.blocks_seen, v.blocks_seen);
  EXPECT_EQ(back.entities_faced, v.entities_faced);
  EXPECT_EQ(back.item_in_hand, v.item_in_hand);
  EXPECT_EQ(back.actor_id, v.actor_id);
  EXPECT_EQ(back.incarnation, v.incarnation);
}

TEST(Wire, OverlongFieldsAreCutAndNamed) {
  Scene v;
  v.blocks_seen.assign(70, "stone");
  auto e = ToSample(v);
  EXPECT_EQ(e.truncated, "blocks_seen");
  EXPECT_EQ(FromSample(e.sample).blocks_seen.size(), 64u);
  Task t;
  t.task_id = std::string(65, 'x');
  t.instruction = std::string(300, 'y');
  auto et = ToSample(t);
  EXPECT_EQ(et.truncated, "task_id");  // the first one
  EXPECT_EQ(FromSample(et.sample).task_id.size(), 64u);
  EXPECT_EQ(FromSample(et.sample).instruction.size(), 256u);
  t = Task{};
  t.negatives.assign(17, "n");
  EXPECT_EQ(ToSample(t).truncated, "negatives");
  t.negatives = {std::string(257, 'z')};
  EXPECT_EQ(ToSample(t).truncated, "negatives");
}

TEST(Wire, TaskAndEmbeddingRoundTrip) {
  Task t{"kill_cow/7", "run", "kill_cow", 7, "kill a cow", {"milk a cow", "shear a sheep"}, "openai", 99, 4};
  auto e = ToSample(t);
  EXPECT_EQ(e.truncated, "");
  const Task bt = FromSample(e.sample);
  EXPECT_EQ(bt.task_id, t.task_id);
  EXPECT_EQ(bt.setup, t.setup);
  EXPECT_EQ(bt.world_seed, t.world_seed);
  EXPECT_EQ(bt.instruction, t.instruction);
  EXPECT_EQ(bt.negatives, t.negatives);
  EXPECT_EQ(bt.backend, t.backend);
  EXPECT_EQ(bt.prompt_hash, t.prompt_hash);
  EXPECT_EQ(bt.revision, t.revision);

  TaskEmbedding te{"kill_cow/7", "run", "kill a cow", 1234, {0.6f, -0.8f}};
  const TaskEmbedding be = FromSample(ToSample(te).sample);
  EXPECT_EQ(be.task_id, te.task_id);
  EXPECT_EQ(be.instruction, te.instruction);
  EXPECT_EQ(be.reward_model_hash, te.reward_model_hash);
  EXPECT_EQ(be.embedding, te.embedding);
}

TEST(Wire, TrajectoryRoundTripsWithoutCopyingOnTheWayOut) {
  Trajectory t;
  t.actor_id = 1;
  t.env_id = 2;
  t.run_id = "run";
  t.incarnation = 3;
  t.seq = 4;
  t.task_id = "shear_sheep/5";
  t.episode_id = 6;
  t.segment_index = 7;
  t.last_segment = true;
  t.first_step = 8;
  t.num_steps = 2;
  t.context_frames = 1;
  t.height = 1;
  t.width = 2;
  t.frames.assign(3 * 1 * 2 * 3, 9);
  t.actions = {1, 2};
  t.log_probs = {-0.5f, -1.5f};
  t.values = {0.25f, 0.75f};
  t.done = {0, 2};
  t.bootstrap_value = 0.125f;
  t.policy_version = 10;
  t.success_counters = {0, 1, 2};
  auto e = ToSample(t);
  EXPECT_EQ(e.sample.frames._buffer, t.frames.data());  // borrowed, not copied
  EXPECT_FALSE(e.sample.frames._release);
  const Trajectory b = FromSample(e.sample);
  EXPECT_EQ(b.actor_id, t.actor_id);
  EXPECT_EQ(b.env_id, t.env_id);
  EXPECT_EQ(b.run_id, t.run_id);
  EXPECT_EQ(b.incarnation, t.incarnation);
  EXPECT_EQ(b.seq, t.seq);
  EXPECT_EQ(b.task_id, t.task_id);
  EXPECT_EQ(b.episode_id, t.episode_id);
  EXPECT_EQ(b.segment_index, t.segment_index);
  EXPECT_EQ(b.last_segment, t.last_segment);
  EXPECT_EQ(b.first_step, t.first_step);
  EXPECT_EQ(b.num_steps, t.num_steps);
  EXPECT_EQ(b.context_frames, t.context_frames);
  EXPECT_EQ(b.height, t.height);
  EXPECT_EQ(b.width, t.width);
  EXPECT_EQ(b.frames, t.frames);
  EXPECT_EQ(b.actions, t.actions);
  EXPECT_EQ(b.log_probs, t.log_probs);
  EXPECT_EQ(b.values, t.values);
  EXPECT_EQ(b.done, t.done);
  EXPECT_EQ(b.bootstrap_value, t.bootstrap_value);
  EXPECT_EQ(b.policy_version, t.policy_version);
  EXPECT_EQ(b.success_counters, t.success_counters);
}

TEST(Wire, RewardWeightsAndModelRoundTrip) {
  Reward r{1, 2, "run", 3, 4, 5, 6, 7, 8, {0.5f, -2.0f}};
  const Reward br = FromSample(ToSample(r).sample);
  EXPECT_EQ(br.actor_id, r.actor_id);
  EXPECT_EQ(br.env_id, r.env_id);
  EXPECT_EQ(br.run_id, r.run_id);
  EXPECT_EQ(br.incarnation, r.incarnation);
  EXPECT_EQ(br.seq, r.seq);
  EXPECT_EQ(br.episode_id, r.episode_id);
  EXPECT_EQ(br.segment_index, r.segment_index);
  EXPECT_EQ(br.reward_server_id, r.reward_server_id);
  EXPECT_EQ(br.reward_model_hash, r.reward_model_hash);
  EXPECT_EQ(br.scores, r.scores);

  Weights w{"policy", "run", 11, 12, 13, {1, 2, 3}};
  const Weights bw = FromSample(ToSample(w).sample);
  EXPECT_EQ(bw.model_name, w.model_name);
  EXPECT_EQ(bw.run_id, w.run_id);
  EXPECT_EQ(bw.version, w.version);
  EXPECT_EQ(bw.learner_incarnation, w.learner_incarnation);
  EXPECT_EQ(bw.content_hash, w.content_hash);
  EXPECT_EQ(bw.blob, w.blob);

  Model m{"policy", "run", "hidden: 128", 14, {4, 5}};
  auto em = ToSample(m);
  EXPECT_EQ(em.truncated, "");
  const Model bm = FromSample(em.sample);
  EXPECT_EQ(bm.model_name, m.model_name);
  EXPECT_EQ(bm.architecture, m.architecture);
  EXPECT_EQ(bm.content_hash, m.content_hash);
  EXPECT_EQ(bm.blob, m.blob);
  m.architecture = std::string(5000, 'a');
  EXPECT_EQ(ToSample(m).truncated, "architecture");
}

}  // namespace
}  // namespace lift::wire
