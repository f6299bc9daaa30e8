#include "lift/proposer/proposer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <deque>
#include <fstream>
#include <sstream>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "lift/proposer/openai_client.h"
#include "mock_openai_server.h"

namespace lift::proposer {
namespace {

std::string TempPath() {
  static int counter = 0;
  return ::testing::TempDir() + "/proposer_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++) +
         "/proposals.jsonl";
}

// Replies from a script; counts asks.
class ScriptedBackend : public Backend {
 public:
  explicit ScriptedBackend(std::deque<Result<std::string>> script, int* asks)
      : script_(std::move(script)), asks_(asks) {}
  std::string Name() const override { return "openai"; }
  std::string Key() const override { return "scripted"; }
  Result<BackendReply> Ask(const ProposalRequest& request) override {
    ++*asks_;
    last_prompt = request.prompt;
    if (script_.empty()) return Status::Unavailable("script exhausted");
    Result<std::string> next = script_.front();
    script_.pop_front();
    if (!next.ok()) return next.status();
    BackendReply r;
    r.text = *next;
    return r;
  }
  std::string last_prompt;

 private:
  std::deque<Result<std::string>> script_;
  int* asks_;
};

StartStateScene Cow() {
  StartStateScene s;
  s.start_state = "milk_cow/171529";
  s.setup = "milk_cow";
  s.world_seed = 171529;
  s.scene = SceneText{{"grass", "grass block"}, {"cow"}, "bucket"};
  return s;
}

BuiltinOptions Canonical() {
  BuiltinOptions o;
  o.paraphrase = false;
  return o;
}

TEST(ProposerTest, ResolveUsesTheCacheAndBumpsRevisions) {
  const std::string path = TempPath();
  Counters counters;
  ProposalStore store(path, BuiltinProposer(Canonical()).Key());
  ProposerOptions options;
  options.max_reproposals = 5;
  Proposer proposer(std::make_unique<BuiltinBackend>(Canonical()), Canonical(), options, &store, &counters);
  Resolution r = proposer.Resolve(Cow());
  ASSERT_EQ(r.outcome, Resolution::Outcome::kProposed);
  EXPECT_EQ(r.proposal.instruction, "milk a cow");
  EXPECT_EQ(r.proposal.revision, 0u);
  EXPECT_EQ(r.proposal.backend, "builtin");
  EXPECT_EQ(r.proposal.prompt_hash, PromptHash(BuildPrompt(Cow().scene)));
  EXPECT_EQ(proposer.Resolve(Cow()).outcome, Resolution::Outcome::kUnchanged);

  StartStateScene night = Cow();
  night.scene = SceneText{{"grass"}, {"zombie"}, "diamond sword"};
  r = proposer.Resolve(night);
  ASSERT_EQ(r.outcome, Resolution::Outcome::kProposed);
  EXPECT_EQ(r.proposal.instruction, "kill a zombie");
  EXPECT_EQ(r.proposal.revision, 1u);
  r = proposer.Resolve(Cow());  // back to the first scene: from the cache
  ASSERT_EQ(r.outcome, Resolution::Outcome::kCached);
  EXPECT_EQ(r.proposal.instruction, "milk a cow");
  EXPECT_EQ(r.proposal.revision, 2u);
  EXPECT_EQ(counters.Get("requests"), 2u);
  EXPECT_EQ(counters.Get("cache_hits"), 1u);
  EXPECT_EQ(counters.Get("unchanged"), 1u);
  EXPECT_EQ(counters.Get("successes"), 2u);
}

TEST(ProposerTest, ReproposalsAreBoundedOverRestarts) {
  const std::string path = TempPath();
  StartStateScene a = Cow(), b = Cow(), c = Cow();
  b.scene.entities = {"pig", "cow"};
  c.scene.entities = {"horse"};
  ProposerOptions options;  // max_reproposals = 1
  {
    Counters counters;
    ProposalStore store(path, BuiltinProposer(Canonical()).Key());
    Proposer p(std::make_unique<BuiltinBackend>(Canonical()), Canonical(), options, &store, &counters);
    EXPECT_EQ(p.Resolve(a).outcome, Resolution::Outcome::kProposed);
    Resolution r = p.Resolve(b);
    EXPECT_EQ(r.outcome, Resolution::Outcome::kProposed);
    EXPECT_EQ(r.proposal.revision, 1u);
    r = p.Resolve(c);  // the bound is reached: the current proposal stays
    EXPECT_EQ(r.outcome, Resolution::Outcome::kUnchanged);
    EXPECT_EQ(r.proposal.revision, 1u);
    EXPECT_EQ(counters.Get("changed_kept"), 1u);
  }
  Counters counters;
  ProposalStore store(path, BuiltinProposer(Canonical()).Key());
  Proposer p(std::make_unique<BuiltinBackend>(Canonical()), Canonical(), options, &store, &counters);
  EXPECT_EQ(p.Resolve(c).outcome, Resolution::Outcome::kUnchanged);  // still bounded
  EXPECT_EQ(counters.Get("requests"), 0u);
  options.repropose_changed_scenes = false;
  Proposer off(std::make_unique<BuiltinBackend>(Canonical()), Canonical(), options, &store, &counters);
  EXPECT_EQ(off.Resolve(a).outcome, Resolution::Outcome::kUnchanged);
}

TEST(ProposerTest, RestartDoesNotAskTheBackendAgain) {
  const std::string path = TempPath();
  int asks = 0;
  {
    Counters counters;
    ProposalStore store(path, "scripted");
    Proposer p(std::make_unique<ScriptedBackend>(
                   std::deque<Result<std::string>>{std::string("Target Task: milk a cow.")}, &asks),
               Canonical(), {}, &store, &counters);
    ASSERT_EQ(p.Resolve(Cow()).outcome, Resolution::Outcome::kProposed);
  }
  EXPECT_EQ(asks, 1);
  Counters counters;
  ProposalStore store(path, "scripted");
  ASSERT_EQ(store.Current().size(), 1u);
  Proposer p(std::make_unique<ScriptedBackend>(std::deque<Result<std::string>>{}, &asks), Canonical(), {}, &store,
             &counters);
  Resolution r = p.Resolve(Cow());
  EXPECT_EQ(r.outcome, Resolution::Outcome::kUnchanged);
  EXPECT_EQ(r.proposal.instruction, "milk a cow");
  EXPECT_EQ(asks, 1);
  EXPECT_EQ(counters.Get("requests"), 0u);
}

TEST(ProposerTest, RejectedRepliesAreRetriedThenFallBackToBuiltin) {
  int asks = 0;
  Counters counters;
  ProposalStore store(TempPath(), "scripted");
  auto backend = std::make_unique<ScriptedBackend>(
      std::deque<Result<std::string>>{std::string("Target Task: (nothing)"), Status::Timeout("slow"),
                                      std::string("Target Task: collect every single block in "
                                                  "the whole world right now")},
      &asks);
  ScriptedBackend* raw = backend.get();
  ProposerOptions o;
  o.reply_retries = 2;
  Proposer p(std::move(backend), Canonical(), o, &store, &counters);
  Resolution r = p.Resolve(Cow());
  ASSERT_EQ(r.outcome, Resolution::Outcome::kProposed);
  EXPECT_EQ(asks, 3);
  EXPECT_EQ(raw->last_prompt, BuildPrompt(Cow().scene));
  EXPECT_TRUE(r.proposal.fallback);
  EXPECT_EQ(r.proposal.backend, "builtin");
  EXPECT_EQ(r.proposal.backend_key, "scripted");
  EXPECT_EQ(r.proposal.instruction, "milk a cow");
  EXPECT_EQ(counters.Get("rejected.nothing"), 1u);
  EXPECT_EQ(counters.Get("rejected.too_long"), 1u);
  EXPECT_EQ(counters.Get("backend_error.timeout"), 1u);
  EXPECT_EQ(counters.Get("retries"), 2u);
  EXPECT_EQ(counters.Get("fallbacks"), 1u);
  EXPECT_EQ(counters.Get("successes"), 0u);
}

// Captures the process log while alive.
class LogCapture {
 public:
  LogCapture() : previous_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text_);
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("capture", sink));
  }
  ~LogCapture() { spdlog::set_default_logger(previous_); }
  std::string text() const { return text_.str(); }

 private:
  std::shared_ptr<spdlog::logger> previous_;
  std::ostringstream text_;
};

TEST(ProposerTest, RepliesThatAreNoTaskAreLoggedCountedAndFallBack) {
  int asks = 0;
  Counters counters;
  ProposalStore store(TempPath(), "scripted");
  const std::string refusal = "I'm sorry, I cannot help with that.</s>";
  const std::string question = "Could you clarify what objects\nare nearby?<|eot_id|>";
  const std::string rambling = "the cow " + std::string(400, 'o') + "\xc3\xa9";
  ProposerOptions o;
  o.reply_retries = 2;
  Proposer p(std::make_unique<ScriptedBackend>(std::deque<Result<std::string>>{refusal, question, rambling}, &asks),
             Canonical(), o, &store, &counters);
  LogCapture log;
  Resolution r = p.Resolve(Cow());
  ASSERT_EQ(r.outcome, Resolution::Outcome::kProposed);
  EXPECT_EQ(asks, 3);
  EXPECT_TRUE(r.proposal.fallback);
  EXPECT_EQ(r.proposal.instruction, "milk a cow");
  EXPECT_EQ(counters.Get("rejected.refusal"), 1u);
  EXPECT_EQ(counters.Get("rejected.question"), 1u);
  EXPECT_EQ(counters.Get("rejected.no_action"), 1u);
  EXPECT_EQ(counters.Get("fallbacks"), 1u);
  const std::string text = log.text();
  // Each rejection names its reason and shows the raw reply on one line.
  EXPECT_NE(text.find("refusal: "), std::string::npos) << text;
  EXPECT_NE(text.find("reply: '" + refusal + "'"), std::string::npos) << text;
  EXPECT_NE(text.find("reply: 'Could you clarify what objects\\nare nearby?<|eot_id|>'"), std::string::npos) << text;
  EXPECT_NE(text.find("... (" + std::to_string(rambling.size()) + " bytes)"), std::string::npos) << text;
  EXPECT_NE(text.find("falling back to the builtin proposer"), std::string::npos) << text;
}

TEST(ProposerTest, ARealServerReplyIsAcceptedOnRetry) {
  int asks = 0;
  Counters counters;
  ProposalStore store(TempPath(), "scripted");
  Proposer p(
      std::make_unique<ScriptedBackend>(std::deque<Result<std::string>>{std::string("As an AI language model, I "
                                                                                    "cannot see your game.<|im_end|>"),
                                                                        std::string("<|im_start|>assistant\nTarget "
                                                                                    "task - milk the cow<|im_end")},
                                        &asks),
      Canonical(), {}, &store, &counters);
  Resolution r = p.Resolve(Cow());
  ASSERT_EQ(r.outcome, Resolution::Outcome::kProposed);
  EXPECT_FALSE(r.proposal.fallback);
  EXPECT_EQ(r.proposal.backend, "openai");
  EXPECT_EQ(r.proposal.instruction, "milk the cow");
  EXPECT_EQ(r.proposal.attempts, 2);
  EXPECT_EQ(counters.Get("rejected.refusal"), 1u);
  EXPECT_EQ(counters.Get("successes"), 1u);
}

TEST(ProposerTest, ReplyExcerptIsOneLineAndBounded) {
  EXPECT_EQ(ReplyExcerpt("a\nb", 10), "a\\nb");
  EXPECT_EQ(ReplyExcerpt("abcdef", 3), "abc... (6 bytes)");
  // "\xc3\xa9" is one character: it is cut whole.
  EXPECT_EQ(ReplyExcerpt("ab\xc3\xa9"
                         "cd",
                         3),
            "ab... (6 bytes)");
}

TEST(ProposerTest, WithoutFallbackTheStartStateFails) {
  int asks = 0;
  Counters counters;
  ProposalStore store(TempPath(), "scripted");
  ProposerOptions o;
  o.reply_retries = 1;
  o.fallback_to_builtin = false;
  Proposer p(std::make_unique<ScriptedBackend>(std::deque<Result<std::string>>{}, &asks), Canonical(), o, &store,
             &counters);
  Resolution r = p.Resolve(Cow());
  EXPECT_EQ(r.outcome, Resolution::Outcome::kFailed);
  EXPECT_TRUE(r.status.IsUnavailable());
  EXPECT_EQ(asks, 2);
  EXPECT_EQ(counters.Get("failed"), 1u);
  EXPECT_TRUE(store.Current().empty());
}

TEST(ProposerTest, OpenAiBackendEndToEnd) {
  testing::MockOpenAiServer server;
  server.Push({200, testing::ChatBody("Target Task: (nothing)"), 0, ""});
  server.Push({200,
               testing::ChatBody("Sure!\nTarget Task: **Milk the cow**\nNegative Tasks: "
                                 "dig the ground, pick a flower"),
               0, ""});
  OpenAiOptions o;
  o.base_url = server.base_url();
  o.model = "m";
  Counters counters;
  auto backend = std::make_unique<OpenAiBackend>(o, &counters);
  ProposalStore store(TempPath(), backend->Key());
  Proposer p(std::move(backend), Canonical(), {}, &store, &counters);
  Resolution r = p.Resolve(Cow());
  ASSERT_EQ(r.outcome, Resolution::Outcome::kProposed);
  EXPECT_EQ(r.proposal.backend, "openai");
  EXPECT_FALSE(r.proposal.fallback);
  EXPECT_EQ(r.proposal.instruction, "milk the cow");
  EXPECT_EQ(r.proposal.negatives, (std::vector<std::string>{"dig the ground", "pick a flower"}));
  EXPECT_EQ(r.proposal.attempts, 2);
  const auto seen = server.requests();
  ASSERT_EQ(seen.size(), 2u);
  const auto first = nlohmann::json::parse(seen[0].body);
  const auto second = nlohmann::json::parse(seen[1].body);
  EXPECT_EQ(first["messages"][0]["content"], BuildPrompt(Cow().scene));
  EXPECT_DOUBLE_EQ(first["temperature"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(second["temperature"].get<double>(), 0.7);
  EXPECT_EQ(counters.Get("rejected.nothing"), 1u);
  EXPECT_EQ(counters.Get("successes"), 1u);
  EXPECT_EQ(counters.Get("http.ok"), 2u);
}

TEST(ProposerTest, FileProposalsAreTakenVerbatim) {
  const std::string path = TempPath();
  const std::string csv = path.substr(0, path.rfind('/')) + "_oracle.csv";
  {
    std::ofstream out(csv);
    out << "task,instruction\nmilk_cow,get milk from a cow and then some more please\n";
  }
  Counters counters;
  auto backend = std::make_unique<FileBackend>(csv);
  ProposalStore store(path, backend->Key());
  Proposer p(std::move(backend), Canonical(), {}, &store, &counters);
  Resolution r = p.Resolve(Cow());
  ASSERT_EQ(r.outcome, Resolution::Outcome::kProposed);
  EXPECT_EQ(r.proposal.instruction, "get milk from a cow and then some more please");
  EXPECT_EQ(r.proposal.backend, "file");
  StartStateScene other = Cow();
  other.start_state = "kill_zombie/1";
  other.setup = "kill_zombie";
  r = p.Resolve(other);  // not in the file: retried, then the builtin answers
  EXPECT_TRUE(r.proposal.fallback);
  EXPECT_EQ(counters.Get("backend_error.not_found"), 3u);
}

}  // namespace
}  // namespace lift::proposer
