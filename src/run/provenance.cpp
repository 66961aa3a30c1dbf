// provenance.json: what ran, with which build, where, how long, and its segments.
#include "run/provenance.hpp"

#include <chrono>
#include <ctime>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "run/atomic_file.hpp"
#include "version.hpp"

namespace greenmps {

void writeProvenance(const std::filesystem::path& path, const Provenance& p) {
  nlohmann::ordered_json j;
  j["version"] = kVersion;
  j["git_commit"] = kGitCommit;
  j["compiler"] = kCompiler;
  j["build_type"] = kBuildType;
  j["status"] = p.status;
  j["reason"] = p.reason;
  j["case_file"] = p.case_file;
  j["case_name"] = p.case_name;
  j["command_line"] = p.command_line;
  j["threads"] = p.threads;
  j["host"] = p.host;
  j["start_time"] = p.start_time;
  j["end_time"] = p.end_time;
  j["wall_seconds"] = p.wall_seconds;
  j["particles"] = p.particles;
  j["fluid"] = p.fluid;
  j["wall"] = p.wall;
  j["dummy"] = p.dummy;
  j["steps"] = p.steps;
  j["simulated_time"] = p.simulated_time;
  j["particle_steps_per_second"] = p.particle_steps_per_second;
  j["mean_ppe_iterations"] = p.mean_ppe_iterations;
  if (const GreenWaterConfig* g = p.green_water) {
    const GreenWaterProtection& q = g->protection;
    nlohmann::ordered_json protection = {{"type", q.type}};
    if (q.type != "none") {
      protection["orientation"] = q.orientation;
      protection["length"] = q.length;
      protection["thickness"] = q.thickness;
      if (q.orientation == "horizontal") protection["level"] = q.level;
      if (q.type == "grating") {
        protection["slat_angle"] = q.slat_angle;
        protection["slat_pitch"] = q.slat_pitch;
        protection["slat_thickness"] = q.slat_thickness;
      }
    }
    j["green_water"] = {{"h0", g->h0},
                        {"h1", g->h1},
                        {"resolution", g->resolution},
                        {"tank_length", g->tank_length},
                        {"tank_height", g->tank_height},
                        {"reservoir_length", g->reservoir_length},
                        {"structure_x", g->structure_x},
                        {"deck_height", g->deck_height},
                        {"b0", g->b0},
                        {"a0_height", g->a0_height},
                        {"a0_thickness", g->a0_thickness},
                        {"wp0_x", g->wp0_x},
                        {"c0_height", g->c0_height},
                        {"protection", protection}};
    // The deck and protection as the lattice built them (null where a body has no particle).
    nlohmann::ordered_json built = {{"deck_height", p.as_built.deck_height}};
    if (q.type != "none") {
      built["protection_length"] = p.as_built.protection_length;
      built["protection_thickness"] = p.as_built.protection_thickness;
    }
    j["green_water"]["as_built"] = built;
  }
  std::vector<RunSegment> segments = p.earlier_segments;
  segments.push_back({kGitCommit, p.threads, p.start_time, p.end_time, p.wall_seconds, p.step_from,
                      std::max(p.steps, p.step_from), p.status});
  double total = 0.0;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const RunSegment& s : segments) {
    total += s.wall_seconds;
    list.push_back({{"git_commit", s.git_commit},
                    {"threads", s.threads},
                    {"start_time", s.start_time},
                    {"end_time", s.end_time},
                    {"wall_seconds", s.wall_seconds},
                    {"step_from", s.step_from},
                    {"step_to", s.step_to},
                    {"status", s.status}});
  }
  j["wall_seconds_total"] = total;
  j["segments"] = list;
  // Invalid UTF-8 (a host name, a command line) is replaced rather than aborting the run.
  const std::string text = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
  writeAtomically(path, [&](std::ostream& out) { out << text << '\n'; });
}

std::vector<RunSegment> readSegments(const std::filesystem::path& path, std::string& problem) {
  problem.clear();
  std::ifstream in(path);
  if (!in) {
    problem = "no " + path.string();
    return {};
  }
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    problem = path.string() + " is not a JSON object";
    return {};
  }
  auto text = [](const nlohmann::json& o, const char* key) {
    return o.contains(key) && o[key].is_string() ? o[key].get<std::string>() : std::string();
  };
  auto number = [](const nlohmann::json& o, const char* key, double fallback) {
    return o.contains(key) && o[key].is_number() ? o[key].get<double>() : fallback;
  };
  // A count read from the file: the fallback when it is not a whole number a long holds (a
  // hand-edited 1e300 would make the conversion undefined).
  auto count = [&](const nlohmann::json& o, const char* key, double fallback) {
    const double v = number(o, key, fallback);
    return std::abs(v) < 9.0e18 && v == std::floor(v) ? static_cast<long>(v)
                                                      : static_cast<long>(fallback);
  };
  auto segment = [&](const nlohmann::json& o) {
    RunSegment s;
    s.git_commit = text(o, "git_commit");
    s.threads = static_cast<int>(std::clamp(count(o, "threads", 1), 1L, 1L << 20));
    s.start_time = text(o, "start_time");
    s.end_time = text(o, "end_time");
    s.wall_seconds = number(o, "wall_seconds", 0.0);
    s.step_from = count(o, "step_from", -1.0);  // -1: not recorded
    s.step_to = count(o, "step_to", static_cast<double>(count(o, "steps", 0.0)));
    s.status = text(o, "status");
    if (s.status == "running") s.status = "killed";
    return s;
  };
  std::vector<RunSegment> out;
  if (j.contains("segments") && j["segments"].is_array()) {
    for (const auto& o : j["segments"])
      if (o.is_object()) out.push_back(segment(o));
  } else {
    out.push_back(segment(j));
  }
  return out;
}

std::string utcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string runStatus(const std::filesystem::path& dir, std::string* reason) {
  std::ifstream in(dir / "provenance.json");
  if (!in) return "";
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (reason && j.contains("reason")) *reason = j.value("reason", "");
    return j.value("status", "");
  } catch (const std::exception&) {
    return "";
  }
}

}  // namespace greenmps
