// Test helper: an OpenAI-protocol server on 127.0.0.1 (random port) with
// scripted responses, in a thread of the test process (cpp-httplib).
//   POST /v1/chat/completions, /v1/completions   scripted (queue, then default)
//   GET  /v1/models                              {"data":[{"id": model}]} or scripted
//   GET  /health                                 {"status":"ok"}
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace lift::proposer::testing {

struct MockResponse {
  int status = 200;
  std::string body;
  double delay_s = 0;
  std::string retry_after;  // Retry-After header when non-empty
};

inline std::string ChatBody(const std::string& text) {
  nlohmann::json j = {
      {"id", "chatcmpl-1"},
      {"object", "chat.completion"},
      {"choices", {{{"index", 0}, {"message", {{"role", "assistant"}, {"content", text}}}, {"finish_reason", "stop"}}}},
      {"usage", {{"prompt_tokens", 10}, {"completion_tokens", 5}}}};
  return j.dump();
}

inline std::string CompletionBody(const std::string& text) {
  nlohmann::json j = {{"id", "cmpl-1"},
                      {"object", "text_completion"},
                      {"choices", {{{"index", 0}, {"text", text}, {"finish_reason", "stop"}}}}};
  return j.dump();
}

class MockOpenAiServer {
 public:
  explicit MockOpenAiServer(std::string model = "mock-model") : model_(std::move(model)) {
    auto complete = [this](const httplib::Request& req, httplib::Response& res) {
      const int now = ++in_flight_;
      int prev = max_in_flight_.load();
      while (now > prev && !max_in_flight_.compare_exchange_weak(prev, now)) {
      }
      MockResponse r;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        requests_.push_back({req.path, req.body, req.get_header_value("Authorization")});
        if (!script_.empty()) {
          r = script_.front();
          script_.pop_front();
        } else {
          r = default_;
        }
      }
      if (r.body.empty() && r.status == 200) {
        r.body = req.path == "/v1/completions" ? CompletionBody(" milk a cow.") : ChatBody("Target Task: milk a cow.");
      }
      if (r.delay_s > 0) {
        std::this_thread::sleep_for(std::chrono::duration<double>(r.delay_s));
      }
      res.status = r.status;
      if (!r.retry_after.empty()) res.set_header("Retry-After", r.retry_after);
      res.set_content(r.body, "application/json");
      --in_flight_;
    };
    server_.Post("/v1/chat/completions", complete);
    server_.Post("/v1/completions", complete);
    server_.Get("/v1/models", [this](const httplib::Request&, httplib::Response& res) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++model_requests_;
      if (!models_script_.empty()) {
        const MockResponse r = models_script_.front();
        models_script_.pop_front();
        res.status = r.status;
        res.set_content(r.body, "application/json");
        return;
      }
      res.set_content(nlohmann::json{{"object", "list"}, {"data", {{{"id", model_}, {"object", "model"}}}}}.dump(),
                      "application/json");
    });
    server_.Get("/health", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(R"({"status":"ok"})", "application/json");
    });
    port_ = server_.bind_to_any_port("127.0.0.1");
    if (port_ <= 0) throw std::runtime_error("mock server: cannot bind 127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!server_.is_running() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  ~MockOpenAiServer() {
    server_.stop();
    thread_.join();
  }

  int port() const { return port_; }
  std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }
  void Push(const MockResponse& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    script_.push_back(r);
  }
  void PushModels(const MockResponse& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    models_script_.push_back(r);
  }
  void SetDefault(const MockResponse& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    default_ = r;
  }
  struct Seen {
    std::string path;
    std::string body;
    std::string authorization;
  };
  std::vector<Seen> requests() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return requests_;
  }
  int model_requests() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return model_requests_;
  }
  int max_in_flight() const { return max_in_flight_; }

 private:
  std::string model_;
  httplib::Server server_;
  int port_ = -1;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::deque<MockResponse> script_;
  std::deque<MockResponse> models_script_;
  MockResponse default_;
  std::vector<Seen> requests_;
  int model_requests_ = 0;
  std::atomic<int> in_flight_{0};
  std::atomic<int> max_in_flight_{0};
};

}  // namespace lift::proposer::testing
