// Consistency checks for received samples. A sample that fails is dropped
// by the receiver, logged with the reason and counted ("dropped.<reason>"),
// and the process keeps running.
#pragma once

#include <string>

#include "lift/common/drop_log.h"
#include "lift/common/status.h"
#include "lift/dds/topics.h"

namespace lift::dds {

// Sizes: frames == (T+ctx)*h*w*3, actions/log_probs/values/done == T, T > 0,
// action indices < num_actions (when num_actions > 0), done flags valid,
// run id equal to `run_id` (when non-empty), every float finite and bounded
// (log-probs <= 0, |values| <= 1e6, |scores| <= 1e4: a finite but huge
// number would overflow PPO's losses). InvalidArgument names the
// first disagreement; the reason key is "bad_size", "bad_value" or
// "wrong_run".
Status CheckTrajectory(const lift_msgs_Trajectory& t, const std::string& run_id, int num_actions = 0);
Status CheckReward(const lift_msgs_Reward& r, const std::string& run_id);
Status CheckTaskEmbedding(const lift_msgs_TaskEmbedding& e, const std::string& run_id);

// Short reason key for a failed check ("bad_size", "bad_value", "wrong_run"):
// lift/common/drop_log.h.
using lift::DropReason;

}  // namespace lift::dds
