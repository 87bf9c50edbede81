// moos-pingpong: the MOOS baseline of `auv bench bus`, a C++ libMOOS client -> MOOSDB -> client
// ping-pong. Built by apps/bench/moos_baseline.py against the libMOOS of ../shared/tools/build-moosdb.
//
//   moos-pingpong --port P --role echo --count N     # answers PING_MOOS with PONG_MOOS
//   moos-pingpong --port P --role ping --count N     # sends the first PING_MOOS, then one per PONG
//
// Each value is the sender's CLOCK_MONOTONIC (std::chrono::steady_clock) in ns; the receiving
// client takes its one-way time in its mail callback (libMOOS's reader thread, the earliest point
// an app can see a message) and answers from there, as the Python bench answers from its Zenoh
// callback. After N messages each side prints one line, "SAMPLES_US v1 v2 ...", and exits.
#include "MOOS/libMOOS/Comms/MOOSAsyncCommClient.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace {
MOOS::MOOSAsyncCommClient client;
std::string role = "echo";
long count = 1000;
std::vector<double> samples;
std::atomic<bool> finished{false};

double now_ns() {
  return static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::steady_clock::now().time_since_epoch()).count());
}

bool OnConnect(void *) {
  client.Register(role == "echo" ? "PING_MOOS" : "PONG_MOOS", 0.0);
  std::printf("CONNECTED\n");
  std::fflush(stdout);
  return true;
}

bool OnMail(void *) {
  MOOSMSG_LIST mail;
  if (!client.Fetch(mail)) return true;
  for (auto &m : mail) {
    if (!m.IsDouble() || finished) continue;
    double t = now_ns();
    samples.push_back((t - m.GetDouble()) / 1000.0);
    if (static_cast<long>(samples.size()) >= count) {
      finished = true;
      if (role == "echo") client.Notify("PONG_MOOS", now_ns());  // the ping side's last one
      continue;
    }
    client.Notify(role == "echo" ? "PONG_MOOS" : "PING_MOOS", now_ns());
  }
  return true;
}
}  // namespace

int main(int argc, char **argv) {
  std::string host = "127.0.0.1", name;
  int port = 9000;
  double timeout_s = 120.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string k = argv[i], v = argv[i + 1];
    if (k == "--host") host = v;
    else if (k == "--port") port = std::atoi(v.c_str());
    else if (k == "--role") role = v;
    else if (k == "--count") count = std::atol(v.c_str());
    else if (k == "--timeout") timeout_s = std::atof(v.c_str());
    else { std::fprintf(stderr, "unknown option %s\n", k.c_str()); return 2; }
  }
  if ((role != "echo" && role != "ping") || count < 1) {
    std::fprintf(stderr, "usage: moos-pingpong --port P --role echo|ping --count N\n");
    return 2;
  }
  samples.reserve(count);
  client.SetQuiet(true);
  client.SetOnConnectCallBack(OnConnect, nullptr);
  client.SetOnMailCallBack(OnMail, nullptr);
  client.Run(host, port, "pingpong-" + role);
  auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  if (role == "ping") {
    // the echo registers first (the bench starts it first); wait for our own registration
    while (!client.IsConnected() && elapsed() < timeout_s)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    client.Notify("PING_MOOS", now_ns());
  }
  while (!finished && elapsed() < timeout_s)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the last answer leaves
  std::string line = "SAMPLES_US";
  char buf[32];
  for (double s : samples) {
    std::snprintf(buf, sizeof buf, " %.3f", s);
    line += buf;
  }
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
  client.Close(true);
  return finished ? 0 : 1;
}
