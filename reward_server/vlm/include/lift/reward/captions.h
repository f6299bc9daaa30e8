// Caption classes of the video-text training data, the rule-based captioner
// (world events -> class) and paraphrases: training wordings (including the
// paper's LLM-style proposals) and a disjoint held-out set for the report.
#pragma once

#include <string>
#include <vector>

#include "lift/world/setup.h"
#include "lift/world/world.h"

namespace lift::reward {

// Class ids 0..7 are the 8 tasks in lift::world::Setup order; the others are
// extra events the world produces (hard negatives with their own captions).
enum CaptionClass : int {
  kCaptionMilkCow = 0,
  kCaptionShearSheep,
  kCaptionHuntChicken,
  kCaptionCollectLogs,
  kCaptionKillCow,
  kCaptionKillSheep,
  kCaptionKillSpider,
  kCaptionKillZombie,
  kCaptionFillWater,
  kCaptionKillPig,
  kCaptionKillHorse,
  kNumCaptionClasses,
};
inline constexpr int kNoCaption = -1;

// "milk_cow", ..., "fill_water", "kill_pig", "kill_horse".
const std::string& CaptionClassName(int cls);
// Class of an event, or kNoCaption ("hit", "dig", "pickup", ... are not
// captioned: a hit without a kill is a hard negative).
int EventCaption(const lift::world::Event& event);
// Training paraphrases of a class (>= 20 each; index 0 is the canonical one).
const std::vector<std::string>& TrainParaphrases(int cls);
// Held-out paraphrases of the 8 tasks, never used in training.
const std::vector<std::string>& HeldOutParaphrases(int cls);
// Rewordings of a class composed from parts, for the text tower's tuning
// (TuneTextTower): frames around its training paraphrases ("try to slay a
// spider", "can you milk the cow?") and sentences that name the target
// first and refer back to it ("spot a spider and slay it", "when you see a
// tree, chop it down"). Deterministic, no duplicates, lower case; none is a
// held-out paraphrase (tested).
const std::vector<std::string>& ComposedParaphrases(int cls);

}  // namespace lift::reward
