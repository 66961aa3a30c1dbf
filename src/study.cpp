// Parameter studies: expansion, member states, the local scheduler and the Slurm emitter.
#include "study.hpp"

#include <fcntl.h>
#include <fnmatch.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <toml++/toml.h>
#include <nlohmann/json.hpp>

#include "case_loader.hpp"
#include "estimate.hpp"
#include "run.hpp"
#include "toml_reader.hpp"
#include "version.hpp"

extern char** environ;

namespace greenmps {

namespace {

namespace fs = std::filesystem;
using toml_reader::Origins;
using toml_reader::TableReader;

constexpr std::size_t kMaxStudyBytes = 1 << 20;
constexpr std::size_t kMaxMembers = 10000;

/// A node's value as TOML text for an override, or "" when it is not a scalar or a flat array.
std::string tomlText(const toml::node& node) {
  if (const auto* s = node.as_string()) {
    std::ostringstream os;
    os << toml::value<std::string>(s->get());
    return os.str();
  }
  if (const auto* i = node.as_integer()) return std::to_string(i->get());
  if (const auto* f = node.as_floating_point()) return toml_reader::formatNumber(f->get());
  if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = node.as_array()) {
    std::string s = "[";
    for (std::size_t k = 0; k < a->size(); ++k) {
      const std::string e = tomlText(*a->get(k));
      if (e.empty() || a->get(k)->is_array()) return "";
      s += (k ? ", " : "") + e;
    }
    return s + "]";
  }
  return "";
}

/// The automatic label of a value: strings as they are, numbers as their shortest text.
std::string autoLabel(const toml::node& node) {
  if (const auto* s = node.as_string()) return s->get();
  std::string t = tomlText(node);
  std::replace(t.begin(), t.end(), '.', 'p');
  return t;
}

bool safeLabel(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '+' ||
           c == '.';
  });
}

struct Axis {
  std::vector<std::string> keys;                 // one, or several set together
  std::vector<std::vector<std::string>> values;  // per value: one TOML text per key
  std::vector<std::string> labels;
};

Axis readAxis(const TableReader& r) {
  r.expectKeys({"key", "values", "labels"});
  Axis axis;
  const toml::node& key = r.required("key");
  const Origins& o = r.origins();
  if (const auto* s = key.as_string()) {
    axis.keys.push_back(s->get());
  } else if (const auto* a = key.as_array()) {
    for (const auto& k : *a) {
      if (!k.is_string()) o.fail(&k, r.path("key") + " must be a string or an array of strings");
      axis.keys.push_back(k.as_string()->get());
    }
  } else {
    o.fail(&key, r.path("key") + " must be a string (a dotted case key) or an array of them");
  }
  if (axis.keys.empty()) o.fail(&key, r.path("key") + " must name at least one case key");
  for (const auto& k : axis.keys) {
    if (k.empty() || k.find('=') != std::string::npos || k.front() == '.' || k.back() == '.') {
      o.fail(&key, r.path("key") + ": \"" + k + "\" is not a dotted case key (e.g. time.step)");
    }
  }
  const toml::node& values = r.required("values");
  const auto* arr = values.as_array();
  if (!arr || arr->empty()) {
    o.fail(&values, r.path("values") + " must be a non-empty array of values");
  }
  for (const auto& v : *arr) {
    std::vector<std::string> texts;
    if (axis.keys.size() == 1) {
      texts.push_back(tomlText(v));
    } else {
      const auto* tuple = v.as_array();
      if (!tuple || tuple->size() != axis.keys.size()) {
        o.fail(&v, r.path("values") + ": with " + std::to_string(axis.keys.size()) +
                       " keys each value must be an array of " + std::to_string(axis.keys.size()) +
                       " values, one per key");
      }
      for (const auto& e : *tuple) texts.push_back(tomlText(e));
    }
    for (const auto& t : texts) {
      if (t.empty()) {
        o.fail(&v, r.path("values") + ": a value must be a string, number, boolean or flat array");
      }
    }
    axis.values.push_back(std::move(texts));
    const toml::node& first = axis.keys.size() == 1 ? v : *v.as_array()->get(0);
    axis.labels.push_back(autoLabel(first));
  }
  if (const toml::node* labels = r.get("labels")) {
    const auto* la = labels->as_array();
    if (!la || la->size() != arr->size()) {
      o.fail(labels, r.path("labels") + " must be an array of " + std::to_string(arr->size()) +
                         " strings, one per value");
    }
    for (std::size_t k = 0; k < la->size(); ++k) {
      const auto* s = la->get(k)->as_string();
      if (!s) o.fail(la->get(k), r.path("labels") + " must hold strings");
      axis.labels[k] = s->get();
    }
  }
  for (std::size_t k = 0; k < axis.labels.size(); ++k) {
    if (!safeLabel(axis.labels[k])) {
      const toml::node* at = r.get("labels") ? r.get("labels") : &values;
      o.fail(at, r.path("labels") + ": \"" + axis.labels[k] +
                     "\" cannot be part of a folder name (letters, digits and "
                     "- _ + . only, at most 64); give the axis labels = [...]");
    }
  }
  return axis;
}

std::vector<std::string> readSetList(const TableReader& r) {
  std::vector<std::string> out;
  const toml::node* node = r.get("set");
  if (!node) return out;
  const auto* a = node->as_array();
  if (!a) r.fail("set", r.path("set") + " must be an array of \"KEY=VALUE\" strings");
  for (const auto& e : *a) {
    const auto* s = e.as_string();
    if (!s || s->get().find('=') == std::string::npos) {
      r.origins().fail(&e, r.path("set") + " must hold \"KEY=VALUE\" strings (as --set)");
    }
    out.push_back(s->get());
  }
  return out;
}

}  // namespace

Study loadStudyFromString(const std::string& text, const std::string& source_name,
                          const fs::path& folder) {
  if (text.size() > kMaxStudyBytes) {
    throw CaseError(source_name, 0, "study file is too large (the limit is 1 MiB)");
  }
  toml::table root = toml_reader::parseDocument(text, source_name);
  Origins origins(source_name);
  const TableReader top(&root, "", "the study file", origins);
  top.expectKeys({"study", "matrix"});
  const TableReader st = top.subTable("study");
  st.expectKeys({"name", "description", "base", "output", "set"});
  Study study;
  study.file = source_name;
  study.name = st.requiredString("name");
  if (!safeLabel(study.name)) {
    st.fail("name", "study.name must be usable as a folder name (letters, digits, - _ + .)");
  }
  study.description = st.string("description", "");
  const std::string base = st.requiredString("base");
  if (base.empty()) st.fail("base", "study.base must name the base case file");
  study.base = fs::path(base).is_absolute() ? fs::path(base) : folder / base;
  std::error_code ec;
  if (!fs::is_regular_file(study.base, ec)) {
    st.fail("base", "study.base: no case file " + study.base.string() +
                        " (paths are relative to the study file's folder)");
  }
  const std::string output = st.string("output", "");
  study.output = output.empty()                   ? fs::path("runs") / study.name
                 : fs::path(output).is_absolute() ? fs::path(output)
                                                  : folder / output;
  const std::vector<std::string> study_set = readSetList(st);

  const auto matrices = top.tableArray("matrix");
  if (matrices.empty()) {
    top.failHere("the study has no [[matrix]]: give at least one, with [[matrix.axis]] tables");
  }
  std::map<std::string, int> names;
  for (const auto& m : matrices) {
    m.expectKeys({"set", "axis"});
    const std::vector<std::string> matrix_set = readSetList(m);
    std::vector<Axis> axes;
    for (const auto& a : m.tableArray("axis")) axes.push_back(readAxis(a));
    if (axes.empty()) m.failHere("a [[matrix]] needs at least one [[matrix.axis]]");
    std::size_t count = 1;
    for (const auto& a : axes) {
      count *= a.values.size();
      if (count > kMaxMembers) {
        m.failHere("this matrix expands to more than " + std::to_string(kMaxMembers) + " members");
      }
    }
    for (std::size_t n = 0; n < count; ++n) {
      StudyMember member;
      member.line = m.line();
      member.overrides = study_set;
      member.overrides.insert(member.overrides.end(), matrix_set.begin(), matrix_set.end());
      // First axis outermost: index digits from the last axis.
      std::vector<std::size_t> pick(axes.size());
      std::size_t rest = n;
      for (std::size_t a = axes.size(); a-- > 0;) {
        pick[a] = rest % axes[a].values.size();
        rest /= axes[a].values.size();
      }
      for (std::size_t a = 0; a < axes.size(); ++a) {
        const Axis& axis = axes[a];
        if (a) member.name += '-';
        member.name += axis.labels[pick[a]];
        for (std::size_t k = 0; k < axis.keys.size(); ++k) {
          const std::string& v = axis.values[pick[a]][k];
          member.overrides.push_back(axis.keys[k] + "=" + v);
          member.values.emplace_back(axis.keys[k], v);
        }
      }
      member.overrides.push_back("case.name=\"" + member.name + "\"");
      if (const auto it = names.find(member.name); it != names.end()) {
        m.failHere("member name \"" + member.name + "\" is produced twice (first by the " +
                   "[[matrix]] at line " + std::to_string(it->second) +
                   "): give the axes labels = [...] that tell the members apart");
      }
      names.emplace(member.name, member.line);
      study.members.push_back(std::move(member));
      if (study.members.size() > kMaxMembers) {
        m.failHere("the study expands to more than " + std::to_string(kMaxMembers) + " members");
      }
    }
  }
  return study;
}

Study loadStudy(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw CaseError(path, 0, "cannot open study file (a folder)");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw CaseError(path, 0, std::string("cannot open study file (") + std::strerror(errno) + ")");
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxStudyBytes) break;
  }
  const fs::path folder = fs::path(path).parent_path();
  return loadStudyFromString(text, path, folder.empty() ? fs::path(".") : folder);
}

std::vector<CaseConfig> loadMembers(const Study& study) {
  std::vector<CaseConfig> configs;
  configs.reserve(study.members.size());
  for (const auto& m : study.members) {
    try {
      configs.push_back(loadCase(study.base.string(), m.overrides));
    } catch (const CaseError& e) {
      throw CaseError(study.file, m.line, "member " + m.name + ": " + e.what());
    }
  }
  return configs;
}

const char* stateName(MemberState s) {
  switch (s) {
    case MemberState::missing:
      return "to run";
    case MemberState::complete:
      return "complete";
    case MemberState::resumable:
      return "to resume";
    case MemberState::failed:
      return "failed";
    case MemberState::changed:
      return "changed";
  }
  return "?";
}

namespace {

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

fs::path memberDir(const Study& study, const StudyMember& m) {
  return study.output / m.name;
}

std::string provenanceStatus(const fs::path& dir, std::string* reason = nullptr) {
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

}  // namespace

MemberState memberState(const Study& study, const StudyMember& member, const CaseConfig& config) {
  const fs::path dir = memberDir(study, member);
  const std::string status = provenanceStatus(dir);
  if (status.empty()) return MemberState::missing;
  const std::string expected = caseToToml(config);
  if (readText(dir / "case.toml") != expected) {
    // Written by another greenmps version (a key added since, its default filled in now):
    // the same case if it reads back to the same case as run.
    try {
      const CaseConfig old = loadCase((dir / "case.toml").string());
      if (caseToToml(old) != expected) return MemberState::changed;
    } catch (const CaseError&) {
      return MemberState::changed;
    }
  }
  if (status == "completed") return MemberState::complete;
  if (status == "failed") return MemberState::failed;
  std::error_code ec;
  if (fs::exists(dir / "checkpoint" / "state.bin", ec) ||
      fs::exists(dir / "checkpoint" / "previous.bin", ec)) {
    return MemberState::resumable;
  }
  return MemberState::missing;
}

std::vector<std::size_t> selectMembers(const Study& study, const std::vector<std::string>& only) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < study.members.size(); ++i) {
    bool take = only.empty();
    for (const auto& pattern : only) {
      if (fnmatch(pattern.c_str(), study.members[i].name.c_str(), 0) == 0) take = true;
    }
    if (take) out.push_back(i);
  }
  return out;
}

namespace {

std::atomic<int> g_study_signal{0};
void onStudySignal(int sig) {
  g_study_signal.store(sig);
}

std::string clock(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  }
  return buf;
}

/// Simulated time reached by a running member: the last step line of its log.txt.
double loggedTime(const fs::path& log) {
  std::ifstream in(log, std::ios::binary | std::ios::ate);
  if (!in) return 0.0;
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 4096);
  in.seekg(from);
  std::string tail(static_cast<std::size_t>(size - from), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  double t = 0.0;
  std::istringstream lines(tail);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || !std::isdigit(static_cast<unsigned char>(line[0]))) continue;
    std::istringstream fields(line);
    long step = 0;
    double time = 0.0;
    if (fields >> step >> time) t = time;
  }
  return t;
}

struct Running {
  std::size_t member;
  pid_t pid;
  double end_time;
  double start_fraction;
};

void writeManifest(const Study& study, const std::vector<MemberState>& states) {
  nlohmann::json j;
  j["study"] = study.name;
  j["description"] = study.description;
  j["study_file"] = fs::absolute(study.file).string();
  j["base"] = fs::absolute(study.base).string();
  j["greenmps"] = std::string(kVersion) + " (" + kGitCommit + ")";
  nlohmann::json members = nlohmann::json::array();
  for (std::size_t i = 0; i < study.members.size(); ++i) {
    const StudyMember& m = study.members[i];
    nlohmann::json e;
    e["name"] = m.name;
    e["folder"] = m.name;
    e["overrides"] = m.overrides;
    nlohmann::json values = nlohmann::json::object();
    for (const auto& [k, v] : m.values) values[k] = v;
    e["values"] = values;
    e["state"] = stateName(states[i]);
    members.push_back(e);
  }
  j["members"] = members;
  fs::create_directories(study.output);
  // A temporary name of this process's own: Slurm array tasks of one study run at once and
  // each writes the manifest (found by tests/study/slurm_cluster.py); the rename is atomic,
  // the last writer wins, and the report reads the members' states from their folders.
  const fs::path tmp = study.output / ("study.json.tmp." + std::to_string(getpid()));
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
  }
  fs::rename(tmp, study.output / "study.json");
}

}  // namespace

std::string greenmpsExecutable(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("greenmps") : p.string();
}

int runStudy(const Study& study, const StudyOptions& options) {
  // Every member, before anything runs (throws CaseError).
  const std::vector<CaseConfig> configs = loadMembers(study);
  std::vector<std::size_t> selected = selectMembers(study, options.only);
  if (selected.empty()) {
    throw CaseError(study.file, 0, "no member of the study matches --only");
  }
  if (options.member_index >= 0) {
    if (static_cast<std::size_t>(options.member_index) >= selected.size()) {
      throw CaseError(study.file, 0,
                      "--member-index " + std::to_string(options.member_index) +
                          " is out of range: the selection has " + std::to_string(selected.size()) +
                          " members (0.." + std::to_string(selected.size() - 1) + ")");
    }
    selected = {selected[static_cast<std::size_t>(options.member_index)]};
  }
  std::vector<MemberState> states(study.members.size(), MemberState::missing);
  for (std::size_t i = 0; i < study.members.size(); ++i) {
    states[i] = memberState(study, study.members[i], configs[i]);
  }
  std::vector<std::string> changed;
  for (std::size_t i : selected) {
    if (states[i] == MemberState::changed) changed.push_back(study.members[i].name);
  }
  if (options.list || !changed.empty()) {
    std::printf("study %s: %zu members (base %s), folder %s\n", study.name.c_str(),
                study.members.size(), study.base.string().c_str(), study.output.string().c_str());
    for (std::size_t k = 0; k < selected.size(); ++k) {
      const StudyMember& m = study.members[selected[k]];
      std::string sets;
      for (const auto& [key, value] : m.values) sets += " " + key + "=" + value;
      std::printf("%4zu  %-32s %-10s%s\n", k, m.name.c_str(), stateName(states[selected[k]]),
                  sets.c_str());
    }
  }
  if (!changed.empty()) {
    std::string list;
    for (const auto& n : changed) list += (list.empty() ? "" : ", ") + n;
    throw CaseError(study.file, 0,
                    "the run folders of " + list +
                        " hold a run of a different case (the study "
                        "or the base case changed since): move or delete those folders under " +
                        study.output.string() + ", they are never overwritten");
  }
  if (options.list) return 0;

  fs::create_directories(study.output / "logs");
  writeManifest(study, states);
  const std::string exe = greenmpsExecutable(options.executable);
  const int jobs = std::max(1, options.jobs);
  const int total_threads =
      options.threads > 0 ? options.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int threads = std::max(1, total_threads / jobs);

  // Work of each member (particle-steps, estimated) for the progress line and ETA.
  std::vector<double> work(study.members.size(), 0.0), end_time(study.members.size(), 0.0);
  std::vector<std::size_t> queue;
  int failed = 0, skipped = 0;
  for (std::size_t i : selected) {
    const CaseConfig& c = configs[i];
    const ResourceEstimate e = estimateResources(c);
    work[i] = e.particles * e.steps;
    end_time[i] = c.time.end;
    const StudyMember& m = study.members[i];
    if (states[i] == MemberState::complete) {
      ++skipped;
      std::fprintf(stderr, "study: %s is complete: skipped\n", m.name.c_str());
    } else if (states[i] == MemberState::failed) {
      std::string reason;
      provenanceStatus(memberDir(study, m), &reason);
      ++failed;
      std::fprintf(stderr, "study: %s failed earlier (%s): not rerun; delete %s to run it again\n",
                   m.name.c_str(), reason.c_str(), memberDir(study, m).string().c_str());
    } else {
      queue.push_back(i);
    }
  }
  double total_work = 0.0, done_work = 0.0;
  for (std::size_t i : queue) total_work += work[i];

  std::signal(SIGINT, onStudySignal);
  std::signal(SIGTERM, onStudySignal);
  g_study_signal.store(0);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<Running> running;
  std::size_t next = 0;
  int completed = 0, interrupted = 0;
  double last_progress = -1e9;
  bool forwarded = false;
  const bool tty = isatty(STDERR_FILENO) != 0;
  std::fprintf(stderr,
               "study %s: %zu member(s) to run, %d complete, %d failed; %d job(s) x %d thread(s)\n",
               study.name.c_str(), queue.size(), skipped, failed, jobs, threads);

  while (next < queue.size() || !running.empty()) {
    const int sig = g_study_signal.load();
    if (sig && !forwarded) {
      // Stop launching; let every running member checkpoint and stop (run handles the signal).
      for (const auto& r : running) kill(r.pid, SIGTERM);
      forwarded = true;
      std::fprintf(stderr,
                   "\nstudy: signal %d: members stop at a checkpoint; rerun the study "
                   "to resume them\n",
                   sig);
    }
    while (!sig && next < queue.size() && running.size() < static_cast<std::size_t>(jobs)) {
      const std::size_t i = queue[next++];
      const StudyMember& m = study.members[i];
      const fs::path dir = memberDir(study, m);
      const bool resume = states[i] == MemberState::resumable;
      std::vector<std::string> args = {exe,          "run",       study.base.string(),    "--out",
                                       dir.string(), "--threads", std::to_string(threads)};
      for (const auto& o : m.overrides) {
        args.push_back("--set");
        args.push_back(o);
      }
      if (resume) args.push_back("--resume");
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      const std::string log = (study.output / "logs" / (m.name + ".txt")).string();
      posix_spawn_file_actions_t fa;
      posix_spawn_file_actions_init(&fa);
      posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(),
                                       O_WRONLY | O_CREAT | O_APPEND, 0644);
      posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
      pid_t pid = 0;
      const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
      posix_spawn_file_actions_destroy(&fa);
      if (rc != 0) {
        throw std::runtime_error("cannot start " + exe + ": " + std::strerror(rc));
      }
      const double start =
          resume && end_time[i] > 0 ? loggedTime(dir / "log.txt") / end_time[i] : 0.0;
      running.push_back({i, pid, end_time[i], start});
      std::fprintf(stderr, "%sstudy: %s %s (log %s)\n", tty ? "\r\033[K" : "",
                   resume ? "resuming" : "starting", m.name.c_str(), log.c_str());
    }
    // Reap finished members.
    for (auto it = running.begin(); it != running.end();) {
      int status = 0;
      const pid_t r = waitpid(it->pid, &status, WNOHANG);
      if (r == 0) {
        ++it;
        continue;
      }
      const StudyMember& m = study.members[it->member];
      const int code = r < 0               ? -1
                       : WIFEXITED(status) ? WEXITSTATUS(status)
                                           : 128 + WTERMSIG(status);
      std::string reason;
      const std::string st = provenanceStatus(memberDir(study, m), &reason);
      done_work += work[it->member] * (1.0 - it->start_fraction);
      if (code == 0 && st == "completed") {
        ++completed;
        states[it->member] = MemberState::complete;
        std::fprintf(stderr, "%sstudy: %s complete\n", tty ? "\r\033[K" : "", m.name.c_str());
      } else if (st == "interrupted" || code == 130) {
        ++interrupted;
        states[it->member] = MemberState::resumable;
        std::fprintf(stderr, "%sstudy: %s interrupted (resumable)\n", tty ? "\r\033[K" : "",
                     m.name.c_str());
      } else {
        ++failed;
        states[it->member] = MemberState::failed;
        std::fprintf(stderr, "%sstudy: %s FAILED (exit %d%s%s): see %s\n", tty ? "\r\033[K" : "",
                     m.name.c_str(), code, reason.empty() ? "" : ", ", reason.c_str(),
                     (study.output / "logs" / (m.name + ".txt")).string().c_str());
      }
      it = running.erase(it);
    }
    const double now = elapsed();
    if (now - last_progress >= (tty ? 1.0 : 30.0) && (!running.empty() || next < queue.size())) {
      last_progress = now;
      double partial = 0.0;
      std::string members;
      for (const auto& r : running) {
        const double f =
            r.end_time > 0
                ? std::min(1.0, loggedTime(memberDir(study, study.members[r.member]) / "log.txt") /
                                    r.end_time)
                : 0.0;
        partial += work[r.member] * std::max(0.0, f - r.start_fraction);
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s%s %.0f%%", members.empty() ? "" : ", ",
                      study.members[r.member].name.c_str(), 100.0 * f);
        members += buf;
      }
      const double done = done_work + partial;
      const double eta = done > 0 ? now * (total_work - done) / done : -1.0;
      std::fprintf(
          stderr, "%sstudy %s: %d/%zu done, running [%s], %.0f%% of the work, elapsed %s, ETA %s%s",
          tty ? "\r\033[K" : "", study.name.c_str(), completed, queue.size(), members.c_str(),
          total_work > 0 ? 100.0 * done / total_work : 0.0, clock(now).c_str(), clock(eta).c_str(),
          tty ? "" : "\n");
    }
    if (!running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  writeManifest(study, states);
  const std::size_t not_started = queue.size() - next;
  std::fprintf(stderr,
               "%sstudy %s: %d run to completion, %d skipped (complete), %d failed, %d "
               "interrupted, %zu not started; %s\n",
               tty ? "\r\033[K" : "", study.name.c_str(), completed, skipped, failed, interrupted,
               not_started, clock(elapsed()).c_str());
  if (g_study_signal.load() || interrupted > 0 || not_started > 0) return 130;
  int rc = failed > 0 ? 3 : 0;
  if (options.report && options.member_index < 0) {
    const std::string out =
        options.report_out.empty() ? (study.output / "report").string() : options.report_out;
    const int report_rc = runReport({study.output.string()}, out);
    if (report_rc != 0 && rc == 0) rc = report_rc;
  }
  return rc;
}

}  // namespace greenmps
