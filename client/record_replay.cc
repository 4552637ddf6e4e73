// SPDX-License-Identifier: Apache-2.0
// `gkplan record --server ADDR --out DIR REQUEST.json…` and
// `gkplan replay DIR --server ADDR`.
//
// A recorded pair is DIR/NAME.request.json (the request exactly as given,
// protobuf JSON) and DIR/NAME.response.json:
//   {"rpc": "Plan", "code": "OK", "message": "", "response": {…PlanResponse…}}
// or, for a request the server refused, the expected code and message and no
// "response". The rpc of a request file is --rpc, or with --rpc auto its name:
// one containing "simulate" is a SimulateRequest, one containing
// "update-belief" an UpdateBeliefRequest, any other a PlanRequest.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "client/remote.h"

namespace gkplan::client {
namespace {

namespace fs = std::filesystem;

enum class Rpc { kPlan, kUpdateBelief, kSimulate };

const char* RpcName(Rpc rpc) {
  switch (rpc) {
    case Rpc::kPlan: return "Plan";
    case Rpc::kUpdateBelief: return "UpdateBelief";
    case Rpc::kSimulate: return "Simulate";
  }
  return "Plan";
}

Rpc RpcFromName(const std::string& name, const std::string& file) {
  if (name == "Plan") return Rpc::kPlan;
  if (name == "UpdateBelief") return Rpc::kUpdateBelief;
  if (name == "Simulate") return Rpc::kSimulate;
  throw CliError(kExitBadInput,
                 file + ": rpc \"" + name + "\" is not one of Plan, UpdateBelief, Simulate");
}

Rpc RpcOfFile(const std::string& flag, const std::string& file) {
  if (flag == "plan") return Rpc::kPlan;
  if (flag == "update-belief") return Rpc::kUpdateBelief;
  if (flag == "simulate") return Rpc::kSimulate;
  const std::string name = fs::path(file).filename().string();
  if (name.find("simulate") != std::string::npos) return Rpc::kSimulate;
  if (name.find("update-belief") != std::string::npos) return Rpc::kUpdateBelief;
  return Rpc::kPlan;
}

/// "dir/drawer.request.json" -> "drawer"; "x/cabinet.json" -> "cabinet".
std::string PairName(const std::string& file) {
  std::string name = fs::path(file).filename().string();
  for (const std::string suffix : {".json", ".request"}) {
    if (name.size() > suffix.size() && name.ends_with(suffix)) {
      name.resize(name.size() - suffix.size());
    }
  }
  return name;
}

std::string JsonString(const std::string& text) {
  google::protobuf::Value value;
  value.set_string_value(text);
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(value, &json);
  return json;
}

/// What a server answered to one request.
struct Answer {
  grpc::Status status;
  std::unique_ptr<google::protobuf::Message> response;  ///< set when OK
};

Answer Call(PlannerBackend& backend, Rpc rpc, const std::string& request_json,
            const std::string& file) {
  Answer answer;
  switch (rpc) {
    case Rpc::kPlan: {
      v1::PlanRequest request;
      convert::ParseJson(request_json, &request, file);
      auto response = std::make_unique<v1::PlanResponse>();
      answer.status = backend.Plan(request, response.get());
      answer.response = std::move(response);
      break;
    }
    case Rpc::kUpdateBelief: {
      v1::UpdateBeliefRequest request;
      convert::ParseJson(request_json, &request, file);
      auto response = std::make_unique<v1::UpdateBeliefResponse>();
      answer.status = backend.UpdateBelief(request, response.get());
      answer.response = std::move(response);
      break;
    }
    case Rpc::kSimulate: {
      v1::SimulateRequest request;
      convert::ParseJson(request_json, &request, file);
      auto response = std::make_unique<v1::SimulateResponse>();
      answer.status = backend.Simulate(request, response.get());
      answer.response = std::move(response);
      break;
    }
  }
  if (!answer.status.ok()) answer.response.reset();
  return answer;
}

std::string RecordedResponse(Rpc rpc, const Answer& answer) {
  std::ostringstream out;
  out << "{\n  \"rpc\": \"" << RpcName(rpc) << "\",\n  \"code\": \""
      << StatusCodeName(answer.status.error_code()) << "\",\n  \"message\": "
      << JsonString(answer.status.error_message());
  if (answer.response) out << ",\n  \"response\": " << convert::ToJson(*answer.response);
  out << "\n}\n";
  return out.str();
}

// ------------------------------------------------------------------ compare

/// Collects the differences of one pair, each as "field: expected X, got Y".
class Diff {
 public:
  void Add(const std::string& field, const std::string& expected, const std::string& got) {
    lines_.push_back(field + ": expected " + expected + ", got " + got);
  }
  template <typename T>
  void Equal(const std::string& field, const T& expected, const T& got) {
    if (!(expected == got)) Add(field, Show(expected), Show(got));
  }
  /// Equal within 1e-9, relative to the larger magnitude when above 1.
  void Near(const std::string& field, double expected, double got) {
    if (std::isnan(expected) && std::isnan(got)) return;
    if (expected == got) return;  // also equal infinities
    const double scale = std::max({1.0, std::abs(expected), std::abs(got)});
    if (!(std::abs(expected - got) <= kTolerance * scale)) Add(field, Show(expected), Show(got));
  }
  template <typename Seq>
  void NearAll(const std::string& field, const Seq& expected, const Seq& got) {
    if (expected.size() != got.size()) {
      Add(field + ".size", Show(expected.size()), Show(got.size()));
      return;
    }
    for (int i = 0; i < expected.size(); ++i) {
      Near(field + "[" + std::to_string(i) + "]", expected[i], got[i]);
    }
  }
  const std::vector<std::string>& lines() const { return lines_; }

 private:
  static constexpr double kTolerance = 1e-9;
  static std::string Show(const std::string& s) { return JsonString(s); }
  static std::string Show(bool b) { return b ? "true" : "false"; }
  static std::string Show(double d) {
    std::ostringstream out;
    out.precision(17);
    out << d;
    return out.str();
  }
  template <typename T>
  static std::string Show(const T& v) {
    std::ostringstream out;
    out << v;
    return out.str();
  }
  std::vector<std::string> lines_;
};

void ComparePlan(const v1::PlanResponse& want, const v1::PlanResponse& got, Diff& diff) {
  diff.Equal("request_id", want.request_id(), got.request_id());
  diff.Equal<std::string>("status", v1::PlanStatus_Name(want.status()),
                          v1::PlanStatus_Name(got.status()));
  diff.Near("expected_cost", want.expected_cost(), got.expected_cost());
  const auto& a = want.policy().nodes();
  const auto& b = got.policy().nodes();
  if (a.size() != b.size()) {
    diff.Add("policy.nodes.size", std::to_string(a.size()), std::to_string(b.size()));
    return;
  }
  for (int i = 0; i < a.size(); ++i) {
    const std::string node = "policy.nodes[" + std::to_string(i) + "]";
    diff.Equal(node + ".id", a[i].id(), b[i].id());
    diff.Equal(node + ".action", a[i].action(), b[i].action());
    diff.Equal(node + ".goal", a[i].goal(), b[i].goal());
    diff.Equal(node + ".dead_end", a[i].dead_end(), b[i].dead_end());
    diff.Equal(node + ".frontier", a[i].frontier(), b[i].frontier());
    if (a[i].outcomes_size() != b[i].outcomes_size()) {
      diff.Add(node + ".outcomes.size", std::to_string(a[i].outcomes_size()),
               std::to_string(b[i].outcomes_size()));
      continue;
    }
    for (int k = 0; k < a[i].outcomes_size(); ++k) {
      const std::string outcome = node + ".outcomes[" + std::to_string(k) + "]";
      const auto& oa = a[i].outcomes(k);
      const auto& ob = b[i].outcomes(k);
      diff.Equal(outcome + ".node", oa.node(), ob.node());
      diff.Near(outcome + ".probability", oa.probability(), ob.probability());
      const std::vector<std::uint32_t> ca(oa.candidates().begin(), oa.candidates().end());
      const std::vector<std::uint32_t> cb(ob.candidates().begin(), ob.candidates().end());
      if (ca != cb) diff.Add(outcome + ".candidates", "other candidates", "these");
    }
  }
}

void CompareUpdateBelief(const v1::UpdateBeliefResponse& want,
                         const v1::UpdateBeliefResponse& got, Diff& diff) {
  diff.NearAll("belief", want.belief(), got.belief());
  diff.NearAll("log_likelihood", want.log_likelihood(), got.log_likelihood());
  diff.Equal("explained", want.explained(), got.explained());
  // Only an unexplained observation has a meaningful worst vertex; when every
  // vertex agrees (error ~0) which one is "worst" is a rounding tie.
  if (!want.explained()) diff.Equal("worst_vertex", want.worst_vertex(), got.worst_vertex());
}

void CompareSimulate(const v1::SimulateResponse& want, const v1::SimulateResponse& got,
                     Diff& diff) {
  if (want.vertices_size() != got.vertices_size()) {
    diff.Add("vertices.size", std::to_string(want.vertices_size()),
             std::to_string(got.vertices_size()));
    return;
  }
  for (int i = 0; i < want.vertices_size(); ++i) {
    const std::string path = "vertices[" + std::to_string(i) + "]";
    const auto& a = want.vertices(i);
    const auto& b = got.vertices(i);
    diff.Equal(path + ".id", a.id(), b.id());
    const auto& pa = a.pose().position();
    const auto& pb = b.pose().position();
    diff.Near(path + ".pose.position.x", pa.x(), pb.x());
    diff.Near(path + ".pose.position.y", pa.y(), pb.y());
    diff.Near(path + ".pose.position.z", pa.z(), pb.z());
    const auto& qa = a.pose().orientation();
    const auto& qb = b.pose().orientation();
    diff.Near(path + ".pose.orientation.w", qa.w(), qb.w());
    diff.Near(path + ".pose.orientation.x", qa.x(), qb.x());
    diff.Near(path + ".pose.orientation.y", qa.y(), qb.y());
    diff.Near(path + ".pose.orientation.z", qa.z(), qb.z());
  }
}

/// The differences between a recorded response file and a fresh answer.
std::vector<std::string> ComparePair(const std::string& recorded_json,
                                     const std::string& response_file, PlannerBackend& backend,
                                     const std::string& request_json,
                                     const std::string& request_file) {
  google::protobuf::Struct recorded;
  convert::ParseJson(recorded_json, &recorded, response_file);
  const auto& fields = recorded.fields();
  const auto text = [&](const char* key) {
    const auto it = fields.find(key);
    if (it == fields.end() || !it->second.has_string_value()) {
      throw CliError(kExitBadInput, response_file + ": \"" + key + "\" missing or not a string");
    }
    return it->second.string_value();
  };
  const Rpc rpc = RpcFromName(text("rpc"), response_file);
  const Answer answer = Call(backend, rpc, request_json, request_file);
  Diff diff;
  diff.Equal<std::string>("code", text("code"), StatusCodeName(answer.status.error_code()));
  diff.Equal("message", text("message"), answer.status.error_message());
  const auto response = fields.find("response");
  if (answer.response && response != fields.end() && diff.lines().empty()) {
    std::string want_json;
    (void)google::protobuf::util::MessageToJsonString(response->second, &want_json);
    const std::unique_ptr<google::protobuf::Message> want(answer.response->New());
    convert::ParseJson(want_json, want.get(), response_file + " response");
    switch (rpc) {
      case Rpc::kPlan:
        ComparePlan(static_cast<const v1::PlanResponse&>(*want),
                    static_cast<const v1::PlanResponse&>(*answer.response), diff);
        break;
      case Rpc::kUpdateBelief:
        CompareUpdateBelief(static_cast<const v1::UpdateBeliefResponse&>(*want),
                            static_cast<const v1::UpdateBeliefResponse&>(*answer.response), diff);
        break;
      case Rpc::kSimulate:
        CompareSimulate(static_cast<const v1::SimulateResponse&>(*want),
                        static_cast<const v1::SimulateResponse&>(*answer.response), diff);
        break;
    }
  } else if (answer.response && response == fields.end() && diff.lines().empty()) {
    diff.Add("response", "none", "a response");
  }
  return diff.lines();
}

struct RecordArgs {
  std::string out;
  std::string rpc = "auto";
  std::vector<std::string> requests;
};

struct ReplayArgs {
  std::string dir;
};

}  // namespace

void RegisterRecordReplayCommands(CLI::App& app, CliContext& ctx) {
  auto record = std::make_shared<RecordArgs>();
  CLI::App* rec = app.add_subcommand(
      "record", "Send requests and store each with its answer as DIR/NAME.{request,response}.json");
  rec->add_option("--out", record->out, "Directory of the recorded pairs")->required();
  rec->add_option("--rpc", record->rpc,
                  "auto (from the file name: *simulate*, *update-belief*, else plan), plan, "
                  "update-belief or simulate")
      ->check(CLI::IsMember({"auto", "plan", "update-belief", "simulate"}))
      ->capture_default_str();
  rec->add_option("requests", record->requests, "Request JSON files")->required();
  AddBackendOptions(rec, ctx);
  rec->callback([&ctx, record] {
    std::error_code ec;
    fs::create_directories(record->out, ec);
    if (ec) throw CliError(kExitBadInput, record->out + ": cannot create (" + ec.message() + ")");
    const std::unique_ptr<PlannerBackend> backend = MakeBackend(ctx.backend);
    for (const auto& file : record->requests) {
      const std::string request_json = ReadInput(file);
      const Rpc rpc = RpcOfFile(record->rpc, file);
      Answer answer;
      try {
        answer = Call(*backend, rpc, request_json, file);
      } catch (const InvalidArgument& e) {
        throw CliError(kExitBadInput, e.what());
      }
      const std::string name = PairName(file);
      const fs::path base = fs::path(record->out) / name;
      WriteOutput(base.string() + ".request.json", request_json);
      WriteOutput(base.string() + ".response.json", RecordedResponse(rpc, answer));
      std::cout << name << ": " << RpcName(rpc) << " " << StatusCodeName(answer.status.error_code())
                << '\n';
    }
  });

  auto replay = std::make_shared<ReplayArgs>();
  CLI::App* rep = app.add_subcommand(
      "replay", "Replay every recorded pair of DIR and report where the answers differ (exit 1)");
  rep->add_option("dir", replay->dir, "Directory of recorded pairs")->required();
  AddBackendOptions(rep, ctx);
  rep->callback([&ctx, replay] {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(replay->dir, ec)) {
      const std::string file = entry.path().filename().string();
      const std::string suffix = ".request.json";
      if (file.size() > suffix.size() && file.ends_with(suffix)) {
        names.push_back(file.substr(0, file.size() - suffix.size()));
      }
    }
    if (ec) throw CliError(kExitBadInput, replay->dir + ": cannot list (" + ec.message() + ")");
    if (names.empty()) throw CliError(kExitBadInput, replay->dir + ": no *.request.json pairs");
    std::sort(names.begin(), names.end());
    const std::unique_ptr<PlannerBackend> backend = MakeBackend(ctx.backend);
    int differing = 0;
    for (const auto& name : names) {
      const fs::path base = fs::path(replay->dir) / name;
      const std::string request_file = base.string() + ".request.json";
      const std::string response_file = base.string() + ".response.json";
      std::vector<std::string> lines;
      try {
        lines = ComparePair(ReadInput(response_file), response_file, *backend,
                            ReadInput(request_file), request_file);
      } catch (const InvalidArgument& e) {
        lines = {e.what()};
      } catch (const CliError& e) {
        lines = {e.what()};
      }
      if (lines.empty()) {
        std::cout << "same " << name << '\n';
        continue;
      }
      ++differing;
      std::cout << "DIFF " << name << '\n';
      for (const auto& line : lines) std::cout << "  " << line << '\n';
    }
    std::cout << "replayed " << names.size() << " pairs: " << differing << " differ\n";
    std::cout.flush();
    if (differing > 0) {
      throw CliError(kExitBackendError, "replay: " + std::to_string(differing) + " of " +
                                            std::to_string(names.size()) + " pairs differ");
    }
  });
}

}  // namespace gkplan::client
