#include "lift/dds/topics.h"

#include <gtest/gtest.h>

#include <set>

#include "lift/dds/participant.h"

namespace lift::dds {
namespace {

TEST(Topics, PartitionsArePrefixedByTheRun) {
  EXPECT_EQ(RunPartition("exp1"), "exp1");
  EXPECT_EQ(ShardPartition("exp1", 3), "exp1.shard.3");
  EXPECT_EQ(AllShardsPattern("exp1"), "exp1.shard.*");
}

TEST(Topics, EveryTopicHasADistinctNameAndKind) {
  std::set<std::string> names = {TopicTraits<lift_msgs_Scene>::kName,         TopicTraits<lift_msgs_Task>::kName,
                                 TopicTraits<lift_msgs_TaskEmbedding>::kName, TopicTraits<lift_msgs_Trajectory>::kName,
                                 TopicTraits<lift_msgs_Reward>::kName,        TopicTraits<lift_msgs_Weights>::kName,
                                 TopicTraits<lift_msgs_Model>::kName,         TopicTraits<lift_msgs_Status>::kName};
  EXPECT_EQ(names.size(), 8u);
  EXPECT_STREQ(TopicKindName(TopicTraits<lift_msgs_Weights>::kKind), "Weights");
}

struct QosView {
  dds_reliability_kind_t reliability;
  dds_durability_kind_t durability;
  dds_history_kind_t history;
  int32_t depth;
  int32_t max_samples;
};

QosView View(const Qos& qos) {
  QosView v{};
  dds_duration_t blocking;
  EXPECT_TRUE(dds_qget_reliability(qos.get(), &v.reliability, &blocking));
  EXPECT_TRUE(dds_qget_durability(qos.get(), &v.durability));
  EXPECT_TRUE(dds_qget_history(qos.get(), &v.history, &v.depth));
  int32_t instances, per_instance;
  v.max_samples = DDS_LENGTH_UNLIMITED;
  dds_qget_resource_limits(qos.get(), &v.max_samples, &instances, &per_instance);
  return v;
}

TEST(Topics, StateTopicsAreReliableTransientLocalKeepLastOne) {
  for (TopicKind kind :
       {TopicKind::kTask, TopicKind::kTaskEmbedding, TopicKind::kWeights, TopicKind::kModel, TopicKind::kScene}) {
    Qos w;
    ApplyWriterQos(kind, {}, w.get());
    const QosView v = View(w);
    EXPECT_EQ(v.reliability, DDS_RELIABILITY_RELIABLE) << TopicKindName(kind);
    EXPECT_EQ(v.durability, DDS_DURABILITY_TRANSIENT_LOCAL) << TopicKindName(kind);
    EXPECT_EQ(v.history, DDS_HISTORY_KEEP_LAST) << TopicKindName(kind);
    EXPECT_EQ(v.depth, 1) << TopicKindName(kind);
    // Late joiners get history only with the durability service set.
    dds_duration_t delay;
    dds_history_kind_t hk;
    int32_t depth, ms, mi, mspi;
    ASSERT_TRUE(dds_qget_durability_service(w.get(), &delay, &hk, &depth, &ms, &mi, &mspi));
    EXPECT_EQ(hk, DDS_HISTORY_KEEP_LAST);
    EXPECT_EQ(depth, 1);
  }
}

TEST(Topics, StreamsAreReliableVolatileKeepAllWithBoundedReaders) {
  Qos w;
  ApplyWriterQos(TopicKind::kTrajectory, {}, w.get());
  EXPECT_EQ(View(w).history, DDS_HISTORY_KEEP_ALL);
  EXPECT_EQ(View(w).durability, DDS_DURABILITY_VOLATILE);
  Qos r;
  ApplyReaderQos(TopicKind::kTrajectory, {}, r.get());
  EXPECT_EQ(View(r).reliability, DDS_RELIABILITY_RELIABLE);
  EXPECT_EQ(View(r).max_samples, 64);
  Qos rr;
  ApplyReaderQos(TopicKind::kReward, {}, rr.get());
  EXPECT_EQ(View(rr).max_samples, 1024);
  Qos custom;
  ReaderOptions o;
  o.max_samples = 8;
  ApplyReaderQos(TopicKind::kTrajectory, o, custom.get());
  EXPECT_EQ(View(custom).max_samples, 8);
}

TEST(Topics, StatusIsBestEffortAndVolatileReaderOptionWorks) {
  Qos s;
  ApplyWriterQos(TopicKind::kStatus, {}, s.get());
  EXPECT_EQ(View(s).reliability, DDS_RELIABILITY_BEST_EFFORT);
  Qos v;
  ReaderOptions o;
  o.volatile_durability = true;
  ApplyReaderQos(TopicKind::kWeights, o, v.get());
  EXPECT_EQ(View(v).durability, DDS_DURABILITY_VOLATILE);
  Qos be;
  ReaderOptions b;
  b.best_effort = true;
  ApplyReaderQos(TopicKind::kTrajectory, b, be.get());
  EXPECT_EQ(View(be).reliability, DDS_RELIABILITY_BEST_EFFORT);
}

}  // namespace
}  // namespace lift::dds
