#include "lift/proposer/openai_client.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "mock_openai_server.h"

namespace lift::proposer {
namespace {

using testing::ChatBody;
using testing::MockOpenAiServer;
using testing::MockResponse;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

OpenAiOptions FastOptions(const MockOpenAiServer& server) {
  OpenAiOptions o;
  o.base_url = server.base_url();
  o.model = "m";
  o.request_timeout_s = 2;
  o.connect_timeout_s = 1;
  o.backoff_initial_s = 0.02;
  o.backoff_max_s = 0.1;
  o.deadline_s = 5;
  o.health_timeout_s = 1;
  return o;
}

// A loopback port nothing listens on.
int ClosedPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

TEST(OpenAiClientTest, ChatSuccessSendsTheOpenAiRequest) {
  MockOpenAiServer server;
  server.Push({200, ChatBody("Target Task: shear a sheep."), 0, ""});
  OpenAiOptions o = FastOptions(server);
  o.api_key = "secret";
  o.system_prompt = "be brief";
  Counters counters;
  OpenAiClient client(o, &counters);
  Result<std::string> r = client.Complete("the prompt", 0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(*r, "Target Task: shear a sheep.");
  const auto seen = server.requests();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].path, "/v1/chat/completions");
  EXPECT_EQ(seen[0].authorization, "Bearer secret");
  const auto body = nlohmann::json::parse(seen[0].body);
  EXPECT_EQ(body["model"], "m");
  ASSERT_EQ(body["messages"].size(), 2u);
  EXPECT_EQ(body["messages"][0]["role"], "system");
  EXPECT_EQ(body["messages"][1]["content"], "the prompt");
  EXPECT_EQ(body["stream"], false);
  EXPECT_EQ(body["max_tokens"], 64);
  EXPECT_EQ(body["seed"], 1);
  EXPECT_EQ(body["stop"], (nlohmann::json{"----", "Input:"}));
  EXPECT_EQ(counters.Get("http.ok"), 1u);
  EXPECT_EQ(counters.Get("http.retries"), 0u);
}

TEST(OpenAiClientTest, CompletionsEndpointAndRetryTemperature) {
  MockOpenAiServer server;
  server.Push({200, testing::CompletionBody(" kill a zombie.\nNegative Tasks: dig."), 0, ""});
  OpenAiOptions o = FastOptions(server);
  o.endpoint = "completions";
  o.extra_body_json = R"({"top_p": 0.9, "grammar": "root ::= .*"})";
  OpenAiClient client(o, nullptr);
  Result<std::string> r = client.Complete("P", 2);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(*r, " kill a zombie.\nNegative Tasks: dig.");
  const auto seen = server.requests();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].path, "/v1/completions");
  EXPECT_TRUE(seen[0].authorization.empty());
  const auto body = nlohmann::json::parse(seen[0].body);
  EXPECT_EQ(body["prompt"], "P");
  EXPECT_FALSE(body.contains("messages"));
  EXPECT_DOUBLE_EQ(body["temperature"].get<double>(), 0.7);
  EXPECT_EQ(body["seed"], 3);
  EXPECT_DOUBLE_EQ(body["top_p"].get<double>(), 0.9);
  EXPECT_EQ(body["grammar"], "root ::= .*");
}

TEST(OpenAiClientTest, RetriesAfter429ThenSucceeds) {
  MockOpenAiServer server;
  server.Push({429, R"({"error":"rate limited"})", 0, "0"});
  server.Push({503, R"({"error":"busy"})", 0, ""});
  server.Push({200, ChatBody("Target Task: explore."), 0, ""});
  Counters counters;
  OpenAiClient client(FastOptions(server), &counters);
  Result<std::string> r = client.Complete("p", 0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(*r, "Target Task: explore.");
  EXPECT_EQ(server.requests().size(), 3u);
  EXPECT_EQ(counters.Get("http.error.http_429"), 1u);
  EXPECT_EQ(counters.Get("http.error.http_5xx"), 1u);
  EXPECT_EQ(counters.Get("http.retries"), 2u);
}

TEST(OpenAiClientTest, ServerErrorsUntilTheDeadline) {
  MockOpenAiServer server;
  server.SetDefault({500, R"({"error":"internal"})", 0, ""});
  OpenAiOptions o = FastOptions(server);
  o.max_retries = 100;
  o.deadline_s = 0.5;
  Counters counters;
  OpenAiClient client(o, &counters);
  const auto start = Clock::now();
  Result<std::string> r = client.Complete("p", 0);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().IsTimeout()) << r.status().ToString();
  EXPECT_NE(r.status().message().find("HTTP 500"), std::string::npos);
  EXPECT_LT(Since(start), 2.0);
  EXPECT_GE(server.requests().size(), 3u);
  EXPECT_EQ(counters.Get("http.error.http_5xx"), server.requests().size());
}

TEST(OpenAiClientTest, RetriesAreBounded) {
  MockOpenAiServer server;
  server.SetDefault({502, "bad gateway", 0, ""});
  OpenAiOptions o = FastOptions(server);
  o.max_retries = 2;
  OpenAiClient client(o, nullptr);
  Result<std::string> r = client.Complete("p", 0);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().IsUnavailable()) << r.status().ToString();
  EXPECT_EQ(server.requests().size(), 3u);
}

TEST(OpenAiClientTest, SlowRepliesPastTheTimeout) {
  MockOpenAiServer server;
  server.SetDefault({200, ChatBody("Target Task: late."), 1.0, ""});
  OpenAiOptions o = FastOptions(server);
  o.request_timeout_s = 0.2;
  o.max_retries = 1;
  Counters counters;
  OpenAiClient client(o, &counters);
  const auto start = Clock::now();
  Result<std::string> r = client.Complete("p", 0);
  ASSERT_FALSE(r.ok());
  EXPECT_LT(Since(start), 0.9);
  EXPECT_EQ(counters.Get("http.error.timeout"), 2u);
  EXPECT_NE(r.status().message().find("timeout"), std::string::npos) << r.status().ToString();
}

TEST(OpenAiClientTest, MalformedJsonIsNotRetried) {
  MockOpenAiServer server;
  server.SetDefault({200, "{\"choices\": [", 0, ""});
  Counters counters;
  OpenAiClient client(FastOptions(server), &counters);
  Result<std::string> r = client.Complete("p", 0);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().IsInvalidArgument());
  EXPECT_EQ(r.status().message().rfind("bad_json", 0), 0u) << r.status().ToString();
  EXPECT_EQ(server.requests().size(), 1u);
  EXPECT_EQ(counters.Get("http.error.bad_json"), 1u);
}

TEST(OpenAiClientTest, EmptyChoices) {
  MockOpenAiServer server;
  server.Push({200, R"({"choices": []})", 0, ""});
  server.Push({200, R"({"choices": [{"index": 0, "message": {"role": "assistant"}}]})", 0, ""});
  Counters counters;
  OpenAiClient client(FastOptions(server), &counters);
  for (int i = 0; i < 2; ++i) {
    Result<std::string> r = client.Complete("p", 0);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().message().rfind("empty_choices", 0), 0u) << r.status().ToString();
  }
  EXPECT_EQ(counters.Get("http.error.empty_choices"), 2u);
}

TEST(OpenAiClientTest, ClientErrorIsNotRetried) {
  MockOpenAiServer server;
  server.SetDefault({404, R"({"error":"model not found"})", 0, ""});
  OpenAiClient client(FastOptions(server), nullptr);
  Result<std::string> r = client.Complete("p", 0);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("http_4xx", 0), 0u) << r.status().ToString();
  EXPECT_EQ(server.requests().size(), 1u);
}

TEST(OpenAiClientTest, ConcurrentRequestsAreBounded) {
  MockOpenAiServer server;
  server.SetDefault({200, ChatBody("Target Task: explore."), 0.15, ""});
  OpenAiOptions o = FastOptions(server);
  o.max_concurrent_requests = 2;
  OpenAiClient client(o, nullptr);
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  for (int i = 0; i < 6; ++i) {
    threads.emplace_back([&] {
      if (client.Complete("p", 0).ok()) ++ok;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok.load(), 6);
  EXPECT_EQ(server.max_in_flight(), 2);
}

TEST(OpenAiClientTest, CancelStopsATransferInProgress) {
  MockOpenAiServer server;
  server.SetDefault({200, ChatBody("Target Task: late."), 1.5, ""});
  OpenAiOptions o = FastOptions(server);
  o.request_timeout_s = 10;
  OpenAiClient client(o, nullptr);
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    client.Cancel();
  });
  const auto start = Clock::now();
  Result<std::string> r = client.Complete("p", 0);
  canceller.join();
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().IsClosed()) << r.status().ToString();
  EXPECT_LT(Since(start), 1.2);
}

TEST(OpenAiClientTest, HealthCheckResolvesTheModel) {
  MockOpenAiServer server("llama-3-8b");
  OpenAiOptions o = FastOptions(server);
  o.model = "";
  OpenAiClient client(o, nullptr);
  ASSERT_TRUE(client.CheckHealth().ok());
  EXPECT_EQ(client.model(), "llama-3-8b");
  ASSERT_TRUE(client.Complete("p", 0).ok());
  EXPECT_EQ(nlohmann::json::parse(server.requests().at(0).body)["model"], "llama-3-8b");
}

TEST(OpenAiClientTest, HealthCheckWaitsForALoadingServer) {
  MockOpenAiServer server;
  server.PushModels({503, R"({"error":{"message":"Loading model"}})", 0, ""});
  OpenAiOptions o = FastOptions(server);
  o.health_timeout_s = 5;
  OpenAiClient client(o, nullptr);
  const Status s = client.CheckHealth();
  EXPECT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(server.model_requests(), 2);
}

TEST(OpenAiClientTest, HealthPathFromTheServerRoot) {
  MockOpenAiServer server;
  OpenAiOptions o = FastOptions(server);
  o.health_path = "/health";
  OpenAiClient client(o, nullptr);
  EXPECT_EQ(client.Url("/health"), "http://127.0.0.1:" + std::to_string(server.port()) + "/health");
  EXPECT_TRUE(client.CheckHealth().ok());
  EXPECT_EQ(server.model_requests(), 0);
}

TEST(OpenAiClientTest, UnreachableServerSaysSoClearly) {
  OpenAiOptions o;
  o.base_url = "http://127.0.0.1:" + std::to_string(ClosedPort()) + "/v1";
  o.health_timeout_s = 0.3;
  o.connect_timeout_s = 0.2;
  OpenAiClient client(o, nullptr);
  const auto start = Clock::now();
  const Status s = client.CheckHealth();
  ASSERT_TRUE(s.IsUnavailable()) << s.ToString();
  EXPECT_NE(s.message().find("unreachable"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(o.base_url + "/models"), std::string::npos) << s.message();
  EXPECT_LT(Since(start), 3.0);
  // Requests fail too, as connection errors.
  o.deadline_s = 0.3;
  o.backoff_initial_s = 0.05;
  Counters counters;
  OpenAiClient c2(o, &counters);
  EXPECT_FALSE(c2.Complete("p", 0).ok());
  EXPECT_GE(counters.Get("http.error.connect"), 1u);
}

TEST(OpenAiClientTest, AKeyOverPlainHttpToAnotherHostIsFlagged) {
  OpenAiOptions o;
  o.api_key = "secret";
  for (const char* url : {"http://10.0.0.5:8080/v1", "http://llm.example:8000", "http://127x.example/v1"}) {
    o.base_url = url;
    EXPECT_TRUE(SendsApiKeyInTheClear(o)) << url;
  }
  for (const char* url :
       {"https://10.0.0.5:8080/v1", "http://localhost:8080/v1", "http://127.0.0.1:8080", "http://[::1]:8080/v1"}) {
    o.base_url = url;
    EXPECT_FALSE(SendsApiKeyInTheClear(o)) << url;
  }
  o.api_key.clear();
  o.base_url = "http://10.0.0.5:8080/v1";
  EXPECT_FALSE(SendsApiKeyInTheClear(o));  // no key, nothing to leak
}

TEST(OpenAiClientTest, OptionsAreValidated) {
  OpenAiOptions o;
  o.base_url = "ftp://x";
  EXPECT_THROW(OpenAiClient(o, nullptr), std::invalid_argument);
  o = OpenAiOptions();
  o.endpoint = "embeddings";
  EXPECT_THROW(OpenAiClient(o, nullptr), std::invalid_argument);
  o = OpenAiOptions();
  o.extra_body_json = "[1]";
  EXPECT_THROW(OpenAiClient(o, nullptr), std::invalid_argument);
  o = OpenAiOptions();
  o.stop = {"a", "b", "c", "d", "e"};
  EXPECT_THROW(OpenAiClient(o, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace lift::proposer
