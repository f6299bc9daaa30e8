// Client for OpenAI-compatible servers (llama.cpp llama-server, vLLM,
// Ollama): POST <base_url>/chat/completions or <base_url>/completions with
// stream=false, libcurl underneath.
//
// Complete(): one reply with HTTP retries. Retried: connection errors,
// timeouts, 408, 429, 5xx, with exponential backoff (Retry-After seconds
// honoured); not retried: other 4xx (InvalidArgument "http_4xx"), a 200
// whose body is not the expected JSON (InvalidArgument "bad_json") or has
// no choice text (InvalidArgument "empty_choices"). The whole call is
// bounded by deadline_s (Timeout), at most max_concurrent_requests calls are
// in flight at once (others wait for a slot within their deadline), and
// Cancel() aborts waits and transfers (Closed).
//
// Every outcome is counted in the Counters passed in: "http.requests",
// "http.ok", "http.retries", "http.error.<reason>" (connect, timeout,
// http_429, http_5xx, http_4xx, bad_json, empty_choices).
// Thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "lift/common/counters.h"
#include "lift/common/status.h"
#include "lift/common/stop.h"
#include "lift/proposer/backend.h"

namespace lift::proposer {

struct OpenAiOptions {
  std::string base_url = "http://127.0.0.1:8080/v1";
  std::string endpoint = "chat";  // "chat" | "completions"
  std::string model;              // "" = first id of GET <base_url>/models
  std::string api_key;            // the key itself ("" = no Authorization header)
  double temperature = 0;
  double retry_temperature = 0.7;
  int max_tokens = 64;
  std::vector<std::string> stop = {"----", "Input:"};
  int64_t seed = 1;
  std::string system_prompt;
  double request_timeout_s = 120;
  double connect_timeout_s = 5;
  int max_retries = 4;
  double backoff_initial_s = 0.5;
  double backoff_max_s = 8;
  double deadline_s = 300;
  int max_concurrent_requests = 2;
  std::string health_path = "models";  // relative to base_url, or "/health"; "" = none
  double health_timeout_s = 30;
  std::string extra_body_json;  // JSON object merged into each request body
};

// Throws std::invalid_argument naming the field when a value is unusable
// (bad URL scheme, endpoint, negative timeouts, extra_body_json not an
// object, more than 4 stop strings).
void ValidateOpenAiOptions(const OpenAiOptions& options);

// True when options carry an API key that would travel unencrypted: a plain
// http:// base_url whose host is not loopback (localhost, 127.0.0.0/8, ::1).
// The client warns once when it is constructed with such options.
bool SendsApiKeyInTheClear(const OpenAiOptions& options);

class OpenAiClient {
 public:
  // counters may be null. Throws like ValidateOpenAiOptions.
  OpenAiClient(const OpenAiOptions& options, Counters* counters);
  ~OpenAiClient();
  OpenAiClient(const OpenAiClient&) = delete;
  OpenAiClient& operator=(const OpenAiClient&) = delete;

  // Polls the health path until it answers 2xx or health_timeout_s passes
  // (a 503 "loading model" or a refused connection are polled again). When
  // the model is unset, takes the first id listed by <base_url>/models.
  // Unavailable with a message that names the URL and the last error;
  // Closed when *stop (may be null) is requested or Cancel() is called.
  Status CheckHealth(const StopToken* stop = nullptr);
  // The text of choices[0] for the prompt; attempt > 0 uses
  // retry_temperature and seed + attempt.
  Result<std::string> Complete(const std::string& prompt, int attempt);
  // Makes waits and transfers in progress (and later calls) return Closed.
  void Cancel();

  const std::string& model() const { return model_; }
  // <base_url>/<path> or <scheme://host:port><path> for "/path".
  std::string Url(const std::string& path) const;
  // The JSON request body Complete() sends (for tests and --dry-run logs).
  std::string RequestBody(const std::string& prompt, int attempt) const;

 private:
  struct HttpResult {
    long status = 0;  // 0 when the transfer failed
    std::string body;
    std::string error;  // curl error when status == 0
    bool timed_out = false;
    double retry_after_s = -1;
  };
  HttpResult Http(const std::string& method, const std::string& url, const std::string& body, double timeout_s);
  bool AcquireSlot(std::chrono::steady_clock::time_point until);
  void ReleaseSlot();
  bool SleepFor(double seconds);  // false when cancelled
  void Count(const std::string& name);

  OpenAiOptions options_;
  Counters* counters_;
  std::string model_;
  std::atomic<bool> cancelled_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  int in_flight_ = 0;
};

class OpenAiBackend : public Backend {
 public:
  OpenAiBackend(const OpenAiOptions& options, Counters* counters);
  std::string Name() const override { return "openai"; }
  std::string Key() const override;
  Result<BackendReply> Ask(const ProposalRequest& request) override;
  void Cancel() override { client_.Cancel(); }
  OpenAiClient& client() { return client_; }

 private:
  OpenAiOptions options_;
  OpenAiClient client_;
};

}  // namespace lift::proposer
